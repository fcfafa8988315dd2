//! Navdata → the flight logic's [`FlightInputs`] (drone.md §1.2 units → §4 units).

use pursuit_drone::control::FlightInputs;
use pursuit_drone::protocol::navdata::Navdata;

/// The demo block's values in plain units at loop time `t_ms`, with the sample's age (the
/// failsafe of drone.md §4.7 reads it). Without a demo block the motion fields stay zero and
/// the drone counts as landed unless the state word says it flies.
pub fn flight_inputs(n: &Navdata, t_ms: u64, navdata_age_ms: u64) -> FlightInputs {
    let demo = n.demo().unwrap_or_default();
    FlightInputs {
        t_ms,
        alt_m: f64::from(demo.altitude_mm) / 1000.0,
        vx_mps: f64::from(demo.vx) / 1000.0,
        vy_mps: f64::from(demo.vy) / 1000.0,
        psi_deg: f64::from(demo.psi_mdeg) / 1000.0,
        battery_pct: demo.battery_pct,
        navdata_age_ms: Some(navdata_age_ms),
        flying: n.state.flying(),
    }
}

/// Inputs when no navdata has ever arrived: the failsafe sees "never", the drone is landed.
pub fn no_navdata(t_ms: u64) -> FlightInputs {
    FlightInputs {
        t_ms,
        navdata_age_ms: None,
        ..FlightInputs::default()
    }
}
