//! The one typed configuration of the station (gcs.md §1.2).
//!
//! Layers, lowest first: [`Config::default`] < TOML file (`--config FILE`) <
//! environment (`PURSUIT_<SECTION>__<KEY>`, e.g. `PURSUIT_SERVER__LISTEN=127.0.0.1:9000`)
//! < command-line flags ([`Overrides`]). Every section is a plain serde struct
//! with documented defaults, so `pursuit config --print` can show the effective
//! values. The libraries contribute their own sections (`link` is
//! `drone::link::LinkConfig`, `pursuit` the loop's vision and flight settings,
//! e.g. `PURSUIT_PURSUIT__FLIGHT__CONTROL__SURGE_CAP=1.0`, `task` the loop task's).
//!
//! A key that no setting has, in the file or the environment, is an error that names it
//! ([`ConfigError::UnknownKeys`]): a typo would otherwise leave the default in force. The
//! check compares with the defaults' key tree, so it holds while every section is a struct
//! of named fields; a map, a `#[serde(alias)]` or an enum variant with fields in a section
//! would need its own rule there.
//!
//! The access token is deliberately *not* part of the configuration: it is a
//! secret (gcs.md §5) and must never be printed with the config. It comes from
//! `--token` / `PURSUIT_TOKEN` or the token file (see [`crate::auth`]).

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};

mod limits;

pub use limits::{ConnectionLimits, SessionConfig, ShutdownConfig, WhenFlying};

use figment::providers::{Env, Format, Serialized, Toml};
use figment::value::{Dict, Value};
use figment::Figment;
use serde::{Deserialize, Serialize};

/// Environment prefix of every configuration variable (gcs.md §1.2).
pub const ENV_PREFIX: &str = "PURSUIT_";

/// The whole station configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default)]
pub struct Config {
    /// HTTP listener, data directory, static UI, body limits.
    pub server: ServerConfig,
    /// The station: telemetry rate, command queue.
    pub station: StationConfig,
    /// The pursuit loop task: idle tick, JPEG quality, HUD.
    pub task: crate::pursuit::task::TaskConfig,
    /// The mission: acquisition, tracking, flight logic (drone.md §4, vision.md §2–4).
    pub pursuit: crate::pursuit::PursuitConfig,
    /// Depth calibration (`/api/calibration/*`, drone.md §4.2).
    pub calibration: pursuit_vision::depth::DepthConfig,
    /// Where the drone is: the built-in simulator or a real AR.Drone.
    pub sim: SimSection,
    /// The AR.Drone link (drone.md §2); its `addr` is ignored when the
    /// simulator runs in-process (the link then uses the simulator's ports).
    pub link: pursuit_drone::link::LinkConfig,
    /// Recordings: folder, auto recording, disk budget (gcs.md §4).
    pub recordings: crate::recorder::RecordingsConfig,
    /// The email photo trigger (gcs.md §3).
    pub mail: crate::mail::config::MailConfig,
}

/// `[server]`: the axum app (gcs.md §1, §5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ServerConfig {
    /// Listen address; all interfaces by default so a phone can reach it (gcs.md §5).
    pub listen: SocketAddr,
    /// Directory holding the generated token file (and later recordings).
    pub data_dir: PathBuf,
    /// Serve the UI from this directory instead of the embedded copy (UI work).
    pub web_dir: Option<PathBuf>,
    /// Largest request body accepted by the JSON routes, bytes (gcs.md §5).
    pub body_limit_bytes: usize,
    /// Target photo uploads (`POST /api/target`).
    pub upload: UploadConfig,
    /// Request rate limits (gcs.md §5).
    pub rate_limit: RateLimitConfig,
    /// Origins besides the station's own that may change state (e.g. a reverse proxy's
    /// `https://gcs.example.org`), gcs.md §5 "Same origin".
    pub allowed_origins: Vec<String>,
    /// Connections and timeouts.
    pub limits: ConnectionLimits,
    /// Session lifetimes.
    pub sessions: SessionConfig,
    /// Messages a second one WebSocket may send (burst twice that); more closes it.
    pub ws_messages_per_s: u32,
    /// Largest side of `GET /api/map.png`, px.
    pub map_max_px: u32,
    /// What a stop does.
    pub shutdown: ShutdownConfig,
    /// HTTPS (`--tls`, `--cert`, `--key`).
    pub tls: crate::tls::TlsConfig,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self {
            listen: SocketAddr::new(IpAddr::V4(Ipv4Addr::UNSPECIFIED), 8080),
            data_dir: default_data_dir(),
            web_dir: None,
            body_limit_bytes: 64 * 1024,
            upload: UploadConfig::default(),
            rate_limit: RateLimitConfig::default(),
            allowed_origins: Vec::new(),
            limits: ConnectionLimits::default(),
            sessions: SessionConfig::default(),
            ws_messages_per_s: 50,
            map_max_px: 1024,
            shutdown: ShutdownConfig::default(),
            tls: crate::tls::TlsConfig::default(),
        }
    }
}

/// `[server.upload]`: limits on an uploaded target photo (gcs.md §5, §3: ≤ 20 MB, ≤ 40 Mpx).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct UploadConfig {
    /// Largest upload body, bytes (the whole multipart request).
    pub max_bytes: usize,
    /// Largest photo, pixels (width × height), checked from the header before decoding.
    pub max_pixels: u64,
    /// Largest side of the photo, pixels (also from the header).
    pub max_side: u32,
    /// A decoded photo is scaled down to at most this many pixels before GHD: a person in a
    /// 2 Mpx photo is still hundreds of pixels tall, and GHD's cost grows with the area.
    pub analysis_max_pixels: u64,
    /// Photos decoded and analysed at once; one more gets 503 `busy` (nothing changed).
    pub concurrent: usize,
}

impl Default for UploadConfig {
    fn default() -> Self {
        Self {
            max_bytes: 20 * 1024 * 1024,
            max_pixels: 40_000_000,
            max_side: 16_384,
            analysis_max_pixels: 2_000_000,
            // One at a time: a 40 Mpx photo needs ≈ 300 MB while it is decoded, and a station
            // has one operator; a second upload meanwhile gets 503 busy.
            concurrent: 1,
        }
    }
}

/// `[server.rate_limit]`: token buckets (gcs.md §5), login per client IP, commands per
/// authenticated client. Generous by default; a request beyond the burst waits for a refill
/// or gets 429. Land-now and emergency are never limited.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RateLimitConfig {
    /// `POST /api/login` attempts in a burst.
    pub login_burst: u32,
    /// One more login attempt every this many ms.
    pub login_refill_ms: u64,
    /// Command requests (every POST/PUT/DELETE but login) in a burst.
    pub command_burst: u32,
    /// One more command request every this many ms.
    pub command_refill_ms: u64,
}

impl Default for RateLimitConfig {
    fn default() -> Self {
        Self {
            login_burst: 20,
            login_refill_ms: 1000,
            command_burst: 200,
            command_refill_ms: 10,
        }
    }
}

/// `$XDG_DATA_HOME/pursuit`, else `$HOME/.local/share/pursuit`, else `./pursuit-data`.
fn default_data_dir() -> PathBuf {
    if let Some(xdg) = std::env::var_os("XDG_DATA_HOME").filter(|v| !v.is_empty()) {
        return PathBuf::from(xdg).join("pursuit");
    }
    match std::env::var_os("HOME").filter(|v| !v.is_empty()) {
        Some(home) => PathBuf::from(home).join(".local/share/pursuit"),
        None => PathBuf::from("pursuit-data"),
    }
}

/// `[station]`: between the loop and the app. (The navdata age that raises the stale alert
/// and marks the link down is the failsafe's, `pursuit.flight.failsafe.navdata_stale_ms`.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct StationConfig {
    /// Telemetry messages per second on `/ws` (gcs.md §1.1 asks for ≥ 10 Hz).
    pub telemetry_hz: f64,
    /// Commands queued for the loop before the app answers "busy" (503).
    pub command_queue: usize,
    /// Trajectory deltas are sent to each WebSocket client this often, ms (gcs.md §1.1: 1 s).
    pub trajectory_period_ms: u64,
}

impl Default for StationConfig {
    fn default() -> Self {
        Self {
            telemetry_hz: 15.0,
            command_queue: 64,
            trajectory_period_ms: 1000,
        }
    }
}

/// `[sim]`: the in-process simulator started by `pursuit serve --sim` (the default).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimSection {
    /// Run the simulator in-process on loopback; `--drone IP` turns it off.
    pub enabled: bool,
    /// Scenario TOML; the built-in default scene when absent.
    pub scenario: Option<PathBuf>,
    /// Folder of person photos laid out like `shared/data/persons/ccp`.
    pub persons_dir: Option<PathBuf>,
    /// Simulated seconds per wall-clock second (drone.md §3).
    pub time_scale: f64,
    /// Seed of every random choice in the simulator.
    pub seed: u64,
    /// A target photo (uploaded or mailed) also places its person into the simulated
    /// world, with look-alikes (docs/simulator.md); `pursuit serve` only.
    pub place_target: bool,
    /// Look-alikes placed with the photo's person (garment hue rotated; 0–3).
    pub lookalikes: usize,
    /// Keep the cut-out of every placed photo in `<data_dir>/sim-people` (the newest 8) and
    /// give the world's own people those looks when no `persons_dir` is set; false opts out.
    pub keep_photos: bool,
}

impl Default for SimSection {
    fn default() -> Self {
        Self {
            enabled: true,
            scenario: None,
            persons_dir: None,
            time_scale: 1.0,
            seed: 0,
            place_target: true,
            lookalikes: 2,
            keep_photos: true,
        }
    }
}

/// The flags of `pursuit serve`, the highest configuration layer. `None` leaves
/// the lower layers alone.
#[derive(Debug, Clone, Default)]
pub struct Overrides {
    /// `--listen ADDR`.
    pub listen: Option<SocketAddr>,
    /// `--web-dir DIR`.
    pub web_dir: Option<PathBuf>,
    /// `--drone IP`: a real drone, no simulator.
    pub drone: Option<IpAddr>,
    /// `--sim`: force the in-process simulator.
    pub sim: bool,
    /// `--tls`: serve HTTPS.
    pub tls: bool,
    /// `--cert FILE` (PEM; implies `--tls`).
    pub cert: Option<PathBuf>,
    /// `--key FILE` (PEM; implies `--tls`).
    pub key: Option<PathBuf>,
}

/// Why the configuration could not be assembled.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// A layer had a value of the wrong type, or the file is not valid TOML.
    #[error("invalid configuration: {0}")]
    Invalid(#[from] Box<figment::Error>),
    /// `--config FILE` names a file that does not exist.
    #[error("config file {0} does not exist")]
    MissingFile(PathBuf),
    /// `--sim` and `--drone` together.
    #[error("--sim and --drone exclude each other")]
    SimAndDrone,
    /// A layer sets keys the configuration does not have: a typo would otherwise leave the
    /// default in force without a word.
    #[error(
        "unknown configuration key(s): {}; `pursuit config --print` shows the settings and their values",
        .0.join(", ")
    )]
    UnknownKeys(Vec<String>),
    /// Float settings are NaN or infinite (TOML's `nan` and `inf`; a `PURSUIT_*` variable's
    /// `nan` is a string, refused as [`ConfigError::Invalid`]): no range a setting is checked
    /// or clamped to has a place for them, and a NaN fails every comparison a range check
    /// makes, so it would slip past one written as "refuse if out of range".
    #[error("{} must be finite numbers, not NaN or infinity", .0.join(", "))]
    NotFinite(Vec<String>),
}

impl Config {
    /// Assembles the layers (defaults < `file` < `PURSUIT_*` environment < `flags`); a key
    /// that no setting has is an error ([`ConfigError::UnknownKeys`]), and so is a float
    /// setting that is NaN or infinite ([`ConfigError::NotFinite`]).
    pub fn load(file: Option<&Path>, flags: &Overrides) -> Result<Config, ConfigError> {
        let fig = Self::figment(file, flags)?;
        let invalid = |e| ConfigError::Invalid(Box::new(e));
        let known: Dict = Figment::from(Serialized::defaults(Config::default()))
            .extract()
            .map_err(invalid)?;
        let given: Dict = fig.extract().map_err(invalid)?;
        let mut unknown = Vec::new();
        unknown_keys(&given, &known, "", &mut unknown);
        if !unknown.is_empty() {
            return Err(ConfigError::UnknownKeys(unknown));
        }
        let cfg: Config = fig.extract().map_err(invalid)?;
        // Checked once every layer is merged and typed: a float the merged tree holds is the
        // one `cfg` has (a variable's `nan` stays a string, which typing refused above).
        let mut bad = Vec::new();
        non_finite(&given, "", &mut bad);
        if !bad.is_empty() {
            return Err(ConfigError::NotFinite(bad));
        }
        Ok(cfg)
    }

    /// The figment behind [`Config::load`], for tools that want provenance.
    pub fn figment(file: Option<&Path>, flags: &Overrides) -> Result<Figment, ConfigError> {
        let mut fig = Figment::from(Serialized::defaults(Config::default()));
        if let Some(path) = file {
            if !path.is_file() {
                return Err(ConfigError::MissingFile(path.to_path_buf()));
            }
            fig = fig.merge(Toml::file(path));
        }
        // Only `SECTION__KEY` variables: PURSUIT_TOKEN and PURSUIT_SHARED are not config.
        fig = fig.merge(
            Env::prefixed(ENV_PREFIX)
                .split("__")
                .filter(|k| k.as_str().contains('.')),
        );
        apply_flags(fig, flags)
    }
}

/// Appends to `out` the dotted path of every key of `given` that `known` (the defaults'
/// tree) does not have. A key whose default is not a table (a value, a list, or an
/// optional table that is off by default) is not looked into.
fn unknown_keys(given: &Dict, known: &Dict, prefix: &str, out: &mut Vec<String>) {
    for (key, value) in given {
        let path = format!("{prefix}{key}");
        match (known.get(key), value) {
            (None, _) => out.push(path),
            (Some(Value::Dict(_, k)), Value::Dict(_, g)) => {
                unknown_keys(g, k, &format!("{path}."), out)
            }
            _ => {}
        }
    }
}

/// Appends to `out` the dotted path of every float in `given` that is NaN or infinite (a
/// list is named once, whichever of its items is).
fn non_finite(given: &Dict, prefix: &str, out: &mut Vec<String>) {
    let bad = |v: &Value| v.to_f64().is_some_and(|f| !f.is_finite());
    for (key, value) in given {
        let path = format!("{prefix}{key}");
        match value {
            Value::Dict(_, d) => non_finite(d, &format!("{path}."), out),
            Value::Array(_, items) if items.iter().any(bad) => out.push(path),
            v if bad(v) => out.push(path),
            _ => {}
        }
    }
}

fn apply_flags(mut fig: Figment, flags: &Overrides) -> Result<Figment, ConfigError> {
    if flags.sim && flags.drone.is_some() {
        return Err(ConfigError::SimAndDrone);
    }
    if let Some(listen) = flags.listen {
        fig = fig.merge(Serialized::default("server.listen", listen));
    }
    if let Some(dir) = &flags.web_dir {
        fig = fig.merge(Serialized::default("server.web_dir", dir));
    }
    if let Some(ip) = flags.drone {
        fig = fig
            .merge(Serialized::default("sim.enabled", false))
            .merge(Serialized::default("link.addr", ip));
    }
    if flags.sim {
        fig = fig.merge(Serialized::default("sim.enabled", true));
    }
    if flags.tls || flags.cert.is_some() || flags.key.is_some() {
        fig = fig.merge(Serialized::default("server.tls.enabled", true));
    }
    if let Some(cert) = &flags.cert {
        fig = fig.merge(Serialized::default("server.tls.cert", cert));
    }
    if let Some(key) = &flags.key {
        fig = fig.merge(Serialized::default("server.tls.key", key));
    }
    Ok(fig)
}

#[cfg(test)]
#[allow(clippy::result_large_err)] // figment::Jail's closures return its (large) error type
mod tests {
    use super::*;
    use figment::Jail;

    #[test]
    fn layers_apply_in_order() {
        Jail::expect_with(|jail| {
            jail.create_file(
                "p.toml",
                "[server]\nlisten = \"127.0.0.1:7000\"\nbody_limit_bytes = 1000\n\
                 [station]\ntelemetry_hz = 20.0\n[task]\njpeg_quality = 60\n",
            )?;
            jail.set_env("PURSUIT_TASK__JPEG_QUALITY", "70");
            jail.set_env("PURSUIT_TOKEN", "not-config");
            let flags = Overrides {
                listen: Some("127.0.0.1:7001".parse().unwrap()),
                ..Default::default()
            };
            let cfg = Config::load(Some(Path::new("p.toml")), &flags).unwrap();
            assert_eq!(cfg.server.listen.port(), 7001, "flag beats file");
            assert_eq!(cfg.server.body_limit_bytes, 1000, "file beats default");
            assert_eq!(cfg.task.jpeg_quality, 70, "env beats file");
            assert_eq!(cfg.station.telemetry_hz, 20.0);
            assert!(cfg.task.hud, "untouched default survives a partial section");
            Ok(())
        });
    }

    #[test]
    fn drone_flag_turns_the_simulator_off() {
        let flags = Overrides {
            drone: Some("192.168.1.1".parse().unwrap()),
            ..Default::default()
        };
        let cfg = Config::load(None, &flags).unwrap();
        assert!(!cfg.sim.enabled);
        assert_eq!(cfg.link.addr, "192.168.1.1".parse::<IpAddr>().unwrap());
        let both = Overrides { sim: true, ..flags };
        assert!(matches!(
            Config::load(None, &both),
            Err(ConfigError::SimAndDrone)
        ));
    }

    #[test]
    fn cert_and_key_flags_turn_tls_on() {
        assert!(
            !Config::load(None, &Overrides::default())
                .unwrap()
                .server
                .tls
                .enabled
        );
        let flags = Overrides {
            cert: Some("c.pem".into()),
            key: Some("k.pem".into()),
            ..Default::default()
        };
        let tls = Config::load(None, &flags).unwrap().server.tls;
        assert!(tls.enabled);
        assert_eq!(tls.cert, Some(PathBuf::from("c.pem")));
        assert_eq!(tls.key, Some(PathBuf::from("k.pem")));
    }

    #[test]
    fn unknown_keys_in_a_file_or_the_environment_are_named() {
        Jail::expect_with(|jail| {
            jail.create_file(
                "typo.toml",
                "[task]\njpeg_quality = 60\n[pursuit.ttt]\ncolour_wieght = 0.4\n[nope]\nx = 1\n",
            )?;
            let err = Config::load(Some(Path::new("typo.toml")), &Overrides::default());
            let Err(ConfigError::UnknownKeys(keys)) = err else {
                panic!("{err:?}");
            };
            assert_eq!(keys, ["nope", "pursuit.ttt.colour_wieght"]);
            jail.set_env("PURSUIT_TASK__JPEG_QUALTY", "70");
            let env = Config::load(None, &Overrides::default());
            assert!(
                matches!(&env, Err(ConfigError::UnknownKeys(k)) if k == &["task.jpeg_qualty"]),
                "{env:?}"
            );
            Ok(())
        });
    }

    #[test]
    fn bad_values_are_typed_errors() {
        Jail::expect_with(|jail| {
            jail.create_file("bad.toml", "[task]\njpeg_quality = \"high\"\n")?;
            let err = Config::load(Some(Path::new("bad.toml")), &Overrides::default());
            assert!(matches!(err, Err(ConfigError::Invalid(_))), "{err:?}");
            let missing = Config::load(Some(Path::new("nope.toml")), &Overrides::default());
            assert!(matches!(missing, Err(ConfigError::MissingFile(_))));
            jail.create_file("nan.toml", "[station]\ntelemetry_hz = nan\n")?;
            let nan = Config::load(Some(Path::new("nan.toml")), &Overrides::default());
            assert!(
                matches!(&nan, Err(ConfigError::NotFinite(k)) if k == &["station.telemetry_hz"]),
                "{nan:?}"
            );
            // Every float is checked, and every bad one named (an environment variable's
            // `nan` is a string, refused as `Invalid` before this check).
            jail.create_file(
                "inf.toml",
                "[station]\ntelemetry_hz = inf\n[sim]\ntime_scale = -inf\n\
                 [pursuit]\nk_range = [1.0, nan]\n",
            )?;
            let all = Config::load(Some(Path::new("inf.toml")), &Overrides::default());
            assert!(
                matches!(&all, Err(ConfigError::NotFinite(k))
                    if k == &["pursuit.k_range", "sim.time_scale", "station.telemetry_hz"]),
                "{all:?}"
            );
            assert!(
                Config::load(None, &Overrides::default()).is_ok(),
                "the defaults are finite"
            );
            Ok(())
        });
    }
}
