//! The shared research data the data tests read at run time (never copied into the
//! repository): a test that needs it fails, with the way to get it, when it is missing.
#![allow(dead_code)]

use std::path::PathBuf;

/// `<shared>/data/<rel>` where `<shared>` is `$PURSUIT_SHARED`, else `../shared` beside the
/// checkout; panics saying how to provide it when it does not exist, so a data test can never
/// pass by skipping.
pub fn shared_data(rel: &str) -> PathBuf {
    let shared = std::env::var_os("PURSUIT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared")));
    let path = shared.join("data").join(rel);
    assert!(
        path.exists(),
        "shared data {} is missing: set PURSUIT_SHARED to the shared folder (the one holding \
         data/{rel}) or place that folder as ../shared beside the checkout",
        path.display()
    );
    path
}
