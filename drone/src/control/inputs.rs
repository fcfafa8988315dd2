//! The drone's measured state as the flight logic sees it.

use serde::{Deserialize, Serialize};

/// One navdata sample in plain units, filled by the pursuit loop from the link's navdata
/// (decoupled from `drone::protocol` so the flight logic tests need no packets).
///
/// Velocities follow the project convention (INTERFACES.md, drone.md §1.2): body frame,
/// `vx` positive = forward, `vy` positive = moving right (east when heading north).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct FlightInputs {
    /// Time of the sample, ms on the loop's monotonic (or simulated) clock.
    pub t_ms: u64,
    /// P_z, altitude above ground, m (navdata altitude mm / 1000).
    pub alt_m: f64,
    /// Forward speed, m/s (navdata vx mm/s / 1000).
    pub vx_mps: f64,
    /// Rightward speed, m/s.
    pub vy_mps: f64,
    /// Heading ψ, degrees clockwise from north (navdata psi millidegrees / 1000).
    pub psi_deg: f64,
    /// Battery charge, percent.
    pub battery_pct: u32,
    /// Age of the latest navdata at `t_ms`, ms; `None` when none has ever arrived.
    pub navdata_age_ms: Option<u64>,
    /// Whether the drone is airborne (navdata state flying bit / ctrl_state).
    pub flying: bool,
}
