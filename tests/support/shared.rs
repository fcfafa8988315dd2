//! The shared research data the data tests read at run time (never copied into the
//! repository): a test that needs it fails, with the way to get it, when it is missing.

use std::path::PathBuf;

/// The shared folder: `$PURSUIT_SHARED`, else `../shared` beside the checkout.
pub fn shared_root() -> PathBuf {
    std::env::var_os("PURSUIT_SHARED")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../shared")))
}

/// `<shared>/data/<rel>`, which must exist; panics saying how to provide it otherwise, so a
/// data test can never pass by skipping.
pub fn shared_data(rel: &str) -> PathBuf {
    let path = shared_root().join("data").join(rel);
    assert!(
        path.exists(),
        "shared data {} is missing: set PURSUIT_SHARED to the shared folder (the one holding \
         data/{rel}) or place that folder as ../shared beside the checkout",
        path.display()
    );
    path
}
