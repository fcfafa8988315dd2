//! Link configuration (drone.md §2) and the drone settings it sends at start.

use serde::{Deserialize, Serialize};
use std::net::{IpAddr, Ipv4Addr};

/// Where the drone is and how to talk to it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LinkConfig {
    /// Drone address (a real AR.Drone 2.0 is 192.168.1.1; the simulator 127.0.0.1).
    pub addr: IpAddr,
    /// AT commands, UDP (5556).
    pub at_port: u16,
    /// Navdata, UDP (5554).
    pub navdata_port: u16,
    /// Video, TCP (5555).
    pub video_port: u16,
    /// Control / config dump, TCP (5559).
    pub control_port: u16,
    /// Period of the command loop, ms (drone.md §1.1: ~30 ms).
    pub command_period_ms: u64,
    /// Resend the navdata wake-up when no navdata came for this long, ms.
    pub navdata_rewake_ms: u64,
    /// Reconnect the video when it was silent this long, ms (drone.md §1.3: 1 s).
    pub video_timeout_ms: u64,
    /// First reconnect delay, ms (doubles up to `video_backoff_max_ms`).
    pub video_backoff_ms: u64,
    /// Longest reconnect delay, ms.
    pub video_backoff_max_ms: u64,
    /// Wait this long for the ACK bit before resending a CONFIG, ms.
    pub config_ack_timeout_ms: u64,
    /// Settings written at connect with the ACK handshake.
    pub setup: DroneSetup,
}

impl Default for LinkConfig {
    fn default() -> Self {
        LinkConfig {
            addr: IpAddr::V4(Ipv4Addr::new(192, 168, 1, 1)),
            at_port: 5556,
            navdata_port: 5554,
            video_port: 5555,
            control_port: 5559,
            command_period_ms: 30,
            navdata_rewake_ms: 500,
            video_timeout_ms: 1000,
            video_backoff_ms: 100,
            video_backoff_max_ms: 2000,
            config_ack_timeout_ms: 500,
            setup: DroneSetup::default(),
        }
    }
}

impl LinkConfig {
    /// A config for a drone (or simulator) at `addr` with the given ports.
    pub fn local(addr: IpAddr, at: u16, navdata: u16, video: u16, control: u16) -> Self {
        LinkConfig {
            addr,
            at_port: at,
            navdata_port: navdata,
            video_port: video,
            control_port: control,
            ..Self::default()
        }
    }
}

/// Drone settings the GCS configures (drone.md §4.1: the manual maxima).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DroneSetup {
    /// `control:altitude_max`, mm.
    pub altitude_max_mm: u32,
    /// `control:control_vz_max`, mm/s (drone.md §4.1: 1000).
    pub control_vz_max: f64,
    /// `control:control_yaw`, rad/s (drone.md §4.1: 2.09).
    pub control_yaw: f64,
    /// `control:euler_angle_max`, rad: 0.25 gives ≈ 3 m/s top speed (drone.md §3).
    pub euler_angle_max: f64,
    /// `control:outdoor`.
    pub outdoor: bool,
    /// `control:flight_without_shell`.
    pub flight_without_shell: bool,
}

impl Default for DroneSetup {
    fn default() -> Self {
        DroneSetup {
            altitude_max_mm: 3000,
            control_vz_max: 1000.0,
            control_yaw: 2.09,
            euler_angle_max: 0.25,
            outdoor: false,
            flight_without_shell: false,
        }
    }
}

impl DroneSetup {
    /// The `(key, value)` CONFIG pairs, demo navdata first (drone.md §1.2:
    /// "The GCS uses demo mode").
    pub fn pairs(&self) -> Vec<(String, String)> {
        let b = |v: bool| if v { "TRUE" } else { "FALSE" }.to_string();
        vec![
            ("general:navdata_demo".into(), "TRUE".into()),
            ("general:navdata_options".into(), "1".into()),
            (
                "control:altitude_max".into(),
                self.altitude_max_mm.to_string(),
            ),
            (
                "control:control_vz_max".into(),
                self.control_vz_max.to_string(),
            ),
            ("control:control_yaw".into(), self.control_yaw.to_string()),
            (
                "control:euler_angle_max".into(),
                self.euler_angle_max.to_string(),
            ),
            ("control:outdoor".into(), b(self.outdoor)),
            (
                "control:flight_without_shell".into(),
                b(self.flight_without_shell),
            ),
        ]
    }
}
