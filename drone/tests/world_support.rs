//! Shared helpers of the world tests (included with `mod world_support;`).
#![allow(dead_code)]

use pursuit_drone::sim::world::scenario::{PersonSpec, Role, Waypoint};
use pursuit_drone::sim::world::Scenario;
use std::path::{Path, PathBuf};

#[path = "data_support/mod.rs"]
mod data_support;

/// The people photos (`$PURSUIT_SHARED/data/persons/ccp` or `<workspace>/../shared/...`); panics
/// saying how to get them when missing.
pub fn persons_dir() -> PathBuf {
    data_support::shared_data("persons/ccp/photos");
    data_support::shared_data("persons/ccp")
}

/// A bare scenario: no noise, blur, exposure or walking motion, so pixels are exact.
pub fn clean(name: &str) -> Scenario {
    let mut s = Scenario::from_toml(
        &format!("name = \"{name}\"\n"),
        Path::new("t.toml"),
        Path::new("."),
    )
    .unwrap();
    s.camera.noise_sigma = 0.0;
    s.camera.exposure_ms = 0.0;
    s.camera.auto_exposure = 0.0;
    s.camera.walking_motion = false;
    s
}

/// A person standing still at (x, y).
pub fn standing(name: &str, role: Role, x: f64, y: f64) -> PersonSpec {
    PersonSpec::walking(name, role, vec![Waypoint::at(x, y)])
}

/// A fresh empty temporary directory path (not created).
pub fn temp_path(tag: &str) -> PathBuf {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos();
    std::env::temp_dir().join(format!(
        "pursuit-world-{tag}-{}-{nanos}",
        std::process::id()
    ))
}
