//! What the mission tests share: the shipped scenarios, the shared persons folder, one run.

use std::path::PathBuf;

use pursuit_lab::mission::{self, MissionConfig, MissionOptions, MissionReport};

/// A shipped scenario (drone/scenarios/NAME.toml).
pub fn scenario(name: &str) -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/drone/scenarios"))
        .join(format!("{name}.toml"))
}

/// The people photos the scenarios name (`$PURSUIT_SHARED/data/persons/ccp`, else
/// `<workspace>/../shared/...`); panics saying how to get them when missing, so a mission never
/// runs with generated looks in their place.
pub fn persons_dir() -> PathBuf {
    pursuit_gcs::shared::shared_data("persons/ccp")
}

/// Runs `name` for `duration_s` simulated seconds at `time_scale`.
pub fn run(name: &str, duration_s: f64, time_scale: f64) -> MissionReport {
    let opts = MissionOptions {
        scenario: scenario(name),
        duration_s: Some(duration_s),
        time_scale: Some(time_scale),
        mode: None,
        persons_dir: Some(persons_dir()),
        config: MissionConfig::default(),
        trace: std::env::var_os("PURSUIT_MISSION_TRACE").map(PathBuf::from),
        record: None,
        viewer: false,
        target_photo: None,
    };
    let rt = tokio::runtime::Runtime::new().expect("runtime");
    let report = rt
        .block_on(mission::run(&opts, |_, _| {}))
        .expect("mission runs");
    eprintln!(
        "{}",
        serde_json::to_string_pretty(&report).expect("report serialises")
    );
    report
}
