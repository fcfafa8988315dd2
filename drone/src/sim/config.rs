//! Configuration and errors of the simulator (INTERFACES.md `drone::sim`).

use super::flight::FlightConfig;
use crate::video::EncoderConfig;
use serde::{Deserialize, Serialize};
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;

/// The five ports of an AR.Drone 2.0 (drone.md §1, §3); 0 = OS-assigned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimPorts {
    /// AT commands, UDP (5556).
    pub at: u16,
    /// Navdata, UDP (5554).
    pub navdata: u16,
    /// Video, TCP (5555).
    pub video: u16,
    /// Control / config dump, TCP (5559).
    pub control: u16,
    /// FTP, TCP (5551).
    pub ftp: u16,
}

impl SimPorts {
    /// The standard AR.Drone ports, for `pursuit sim`.
    pub const STANDARD: SimPorts = SimPorts {
        at: 5556,
        navdata: 5554,
        video: 5555,
        control: 5559,
        ftp: 5551,
    };
    /// All OS-assigned, for in-process simulators (tests, `pursuit serve`).
    pub const ANY: SimPorts = SimPorts {
        at: 0,
        navdata: 0,
        video: 0,
        control: 0,
        ftp: 0,
    };
}

impl Default for SimPorts {
    fn default() -> Self {
        SimPorts::STANDARD
    }
}

/// How the simulated clock runs (drone.md §3 "Clock").
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockSetting {
    /// Simulated time = wall time × `time_scale`.
    #[default]
    Scaled,
    /// Simulated time only advances through [`super::SimHandle::step`].
    Manual,
}

/// Everything the simulator needs to start.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct SimConfig {
    /// Address to bind (`pursuit sim --bind`, default 127.0.0.1).
    pub bind: IpAddr,
    /// Ports (0 = OS-assigned).
    pub ports: SimPorts,
    /// Scenario file (TOML, drone.md §3); `None` = the default scene. Its
    /// `[drone]` start pose places the drone.
    pub scenario: Option<PathBuf>,
    /// Folder of people photos laid out like `shared/data/persons/ccp`.
    pub persons_dir: Option<PathBuf>,
    /// Photos users have given, kept by the station ([`super::world::given`]):
    /// without `persons_dir` the scenario's people take their looks from here.
    pub given_dir: Option<PathBuf>,
    /// `pursuit sim --person PHOTO`: the scenario's target (or a target added walking
    /// across the view) gets the look of this photo, cut out by GrabCut.
    pub person_photo: Option<PathBuf>,
    /// Simulated seconds per wall second (`--time-scale`).
    pub time_scale: f64,
    /// Clock mode (manual stepping is for in-process tests).
    pub clock: ClockSetting,
    /// Seed of every random process (hover drift, noise).
    pub seed: u64,
    /// Flight model tunables.
    pub flight: FlightConfig,
    /// Video encoder tunables.
    pub video: EncoderConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            bind: IpAddr::V4(Ipv4Addr::LOCALHOST),
            ports: SimPorts::ANY,
            scenario: None,
            persons_dir: None,
            given_dir: None,
            person_photo: None,
            time_scale: 1.0,
            clock: ClockSetting::Scaled,
            seed: 1,
            flight: FlightConfig::default(),
            video: EncoderConfig::default(),
        }
    }
}

/// Why the simulator could not start.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A port could not be bound.
    #[error("cannot bind {what} on {addr}: {source}")]
    Bind {
        /// Which port.
        what: &'static str,
        /// The address.
        addr: std::net::SocketAddr,
        /// The OS error.
        source: std::io::Error,
    },
    /// Bad configuration value.
    #[error("invalid simulator configuration: {0}")]
    Config(String),
    /// The scene could not be built (scenario, textures).
    #[error("scene: {0}")]
    Scene(String),
    /// The video encoder could not start.
    #[error(transparent)]
    Video(#[from] crate::video::VideoError),
}
