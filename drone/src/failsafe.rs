//! Failsafes (drone.md §4.7): navdata age, battery thresholds, geofence — pure functions the
//! pursuit loop calls every tick, after the autopilot and manual input decided what to do.
//!
//! Order in the loop: [`check`] first (stale navdata → hover; battery → return and land / land
//! now), then [`geofence`] on the PCMD about to be sent (→ hover at the fence). A landing
//! ordered here must also disarm the autopilot (`autopilot::Event::LandNow`), or armed standby
//! would take off again.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::control::{ControlConfig, FlightInputs, Pcmd};
use crate::mapping::{MapPoint, Pose};

/// Failsafe settings (drone.md §4.7).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct FailsafeConfig {
    /// Navdata older than this: command hover and alert, ms (§4.7: 250).
    pub navdata_stale_ms: u64,
    /// Navdata older than this: the drone hovers by itself (its 2 s watchdog); the GCS
    /// reconnects and reports, ms (§4.7: 2000).
    pub navdata_lost_ms: u64,
    /// Battery at or below this: return to the map centre and land, % (§4.7: 15).
    pub battery_return_pct: u32,
    /// Battery at or below this: land now, % (§4.7: 10).
    pub battery_land_pct: u32,
    /// At `battery_return_pct`: fly home first (`true`) or land where the drone is.
    pub return_home: bool,
    /// Geofence square half side, m, centred on the take-off point (default: the 10 m map).
    pub fence_half_side_m: Option<f64>,
    /// Optional geofence radius from the take-off point, m.
    pub fence_radius_m: Option<f64>,
    /// Altitude cap, m (the AR.Drone's default `control:altitude_max` is 3 m).
    pub max_alt_m: Option<f64>,
    /// How far ahead a command is projected for the geofence, s.
    pub fence_horizon_s: f64,
}

impl Default for FailsafeConfig {
    fn default() -> Self {
        Self {
            navdata_stale_ms: 250,
            navdata_lost_ms: 2000,
            battery_return_pct: 15,
            battery_land_pct: 10,
            return_home: true,
            fence_half_side_m: Some(5.0),
            fence_radius_m: None,
            max_alt_m: Some(3.0),
            fence_horizon_s: 1.0,
        }
    }
}

/// Why a failsafe acted (telemetry `alerts`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "alert", rename_all = "snake_case")]
pub enum Alert {
    /// Navdata is older than `navdata_stale_ms`.
    NavdataStale {
        /// Age, ms.
        age_ms: u64,
    },
    /// No navdata for `navdata_lost_ms` (or ever).
    NavdataLost,
    /// Battery at or below the return threshold.
    BatteryLow {
        /// Charge, %.
        pct: u32,
    },
    /// Battery at or below the land-now threshold.
    BatteryCritical {
        /// Charge, %.
        pct: u32,
    },
    /// The command would have crossed the geofence.
    Geofence,
}

impl fmt::Display for Alert {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NavdataStale { age_ms } => write!(f, "navdata {age_ms} ms old: hovering"),
            Self::NavdataLost => f.write_str("navdata lost: drone hovers by itself, reconnecting"),
            Self::BatteryLow { pct } => write!(f, "battery {pct}%: returning home to land"),
            Self::BatteryCritical { pct } => write!(f, "battery {pct}%: landing now"),
            Self::Geofence => f.write_str("geofence: hovering at the fence"),
        }
    }
}

/// What a failsafe imposes instead of the normal command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Override {
    /// Send hover (PCMD flag 0).
    Hover(Alert),
    /// Navigate to the map centre (`control::navigate` to [`MapPoint::ORIGIN`]).
    FlyHome(Alert),
    /// Land (at home, or `return_home = false`).
    Land(Alert),
    /// Land now.
    LandNow(Alert),
}

/// How fresh navdata is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NavdataHealth {
    /// Younger than `navdata_stale_ms`.
    Fresh,
    /// Stale: hover and alert.
    Stale(u64),
    /// Lost (or never received): the drone hovers by itself; reconnect and report.
    Lost,
}

/// Classifies the navdata age (§4.7).
pub fn navdata_health(cfg: &FailsafeConfig, age_ms: Option<u64>) -> NavdataHealth {
    match age_ms {
        Some(a) if a < cfg.navdata_stale_ms => NavdataHealth::Fresh,
        Some(a) if a < cfg.navdata_lost_ms => NavdataHealth::Stale(a),
        _ => NavdataHealth::Lost,
    }
}

/// The failsafe override for this tick, if any, for a flying drone at `position` (§4.7).
///
/// Stale navdata wins (nothing else it says can be trusted): hover. Then battery ≤ 10 %: land
/// now; ≤ 15 %: fly home, and land once within `arrival_radius_m` of the centre.
pub fn check(
    cfg: &FailsafeConfig,
    inputs: &FlightInputs,
    position: MapPoint,
    arrival_radius_m: f64,
) -> Option<Override> {
    if !inputs.flying {
        return None;
    }
    match navdata_health(cfg, inputs.navdata_age_ms) {
        NavdataHealth::Fresh => {}
        NavdataHealth::Stale(age_ms) => {
            return Some(Override::Hover(Alert::NavdataStale { age_ms }))
        }
        NavdataHealth::Lost => return Some(Override::Hover(Alert::NavdataLost)),
    }
    let pct = inputs.battery_pct;
    if pct <= cfg.battery_land_pct {
        return Some(Override::LandNow(Alert::BatteryCritical { pct }));
    }
    if pct <= cfg.battery_return_pct {
        let alert = Alert::BatteryLow { pct };
        let home = position.distance(MapPoint::ORIGIN) <= arrival_radius_m;
        return Some(if cfg.return_home && !home {
            Override::FlyHome(alert)
        } else {
            Override::Land(alert)
        });
    }
    None
}

/// Whether a take-off may be commanded: fresh navdata and a battery above the return threshold
/// (a take-off that the battery failsafe would answer with a landing is refused up front).
pub fn may_take_off(cfg: &FailsafeConfig, inputs: &FlightInputs) -> Result<(), Alert> {
    match navdata_health(cfg, inputs.navdata_age_ms) {
        NavdataHealth::Fresh => {}
        NavdataHealth::Stale(age_ms) => return Err(Alert::NavdataStale { age_ms }),
        NavdataHealth::Lost => return Err(Alert::NavdataLost),
    }
    if inputs.battery_pct <= cfg.battery_return_pct {
        return Err(Alert::BatteryLow {
            pct: inputs.battery_pct,
        });
    }
    Ok(())
}

/// Whether a take-off the user asked for, refused with `alert` after it has waited `waited_ms`,
/// stays pending (§4.7): stale navdata is a hiccup that passes, so it is waited out for up to
/// `navdata_lost_ms`; lost navdata and a low battery are not.
pub fn take_off_waits(cfg: &FailsafeConfig, alert: &Alert, waited_ms: u64) -> bool {
    matches!(alert, Alert::NavdataStale { .. }) && waited_ms < cfg.navdata_lost_ms
}

/// How far `p` (at altitude `z`) is outside the fence, m (0 inside). Public so missions can
/// count the true pose's excursions with the same fence the loop enforces.
pub fn violation(cfg: &FailsafeConfig, p: MapPoint, z: f64) -> f64 {
    let square = cfg
        .fence_half_side_m
        .map_or(0.0, |h| (p.x.abs() - h).max(p.y.abs() - h).max(0.0));
    let circle = cfg
        .fence_radius_m
        .map_or(0.0, |r| (p.distance(MapPoint::ORIGIN) - r).max(0.0));
    let alt = cfg.max_alt_m.map_or(0.0, |m| (z - m).max(0.0));
    square + circle + alt
}

/// The geofence (§4.7): `Err(Alert::Geofence)` — send hover instead — when `pcmd`, held for
/// `fence_horizon_s` from `pose`, would take the drone outside the fence or further outside
/// than it already is. A command back towards the inside is always allowed (a drone that
/// drifted out can return), and so is any command that stays inside.
///
/// The PCMD is turned into a map velocity with the drone's full-range maxima of
/// [`ControlConfig`]: forward = −pitch · max speed, right = roll · max speed, up = gaz · max vz.
pub fn geofence(
    cfg: &FailsafeConfig,
    control: &ControlConfig,
    pose: &Pose,
    pcmd: &Pcmd,
) -> Result<(), Alert> {
    let h = cfg.fence_horizon_s;
    let forward = -f64::from(pcmd.pitch) * control.drone_max_speed_mps * h;
    let right = f64::from(pcmd.roll) * control.drone_max_speed_mps * h;
    let (s, c) = pose.psi_deg.to_radians().sin_cos();
    let next = MapPoint::new(
        pose.x + forward * c - right * s,
        pose.y + forward * s + right * c,
    );
    let next_z = pose.z + f64::from(pcmd.gaz) * control.drone_max_vz_mps * h;
    let now = violation(cfg, pose.point(), pose.z);
    let then = violation(cfg, next, next_z);
    if then > 0.0 && then > now {
        Err(Alert::Geofence)
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flying(age: Option<u64>, battery: u32) -> FlightInputs {
        FlightInputs {
            navdata_age_ms: age,
            battery_pct: battery,
            flying: true,
            ..Default::default()
        }
    }

    /// The defaults under test; `defaults_are_the_spec_values` pins them to drone.md §4.7.
    fn cfg() -> FailsafeConfig {
        FailsafeConfig::default()
    }

    #[test]
    fn defaults_are_the_spec_values() {
        let d = cfg();
        assert_eq!(
            (d.navdata_stale_ms, d.navdata_lost_ms),
            (250, 2000),
            "§4.7 navdata ages"
        );
        assert_eq!(
            (d.battery_return_pct, d.battery_land_pct),
            (15, 10),
            "§4.7 battery thresholds"
        );
        assert_eq!(d.max_alt_m, Some(3.0), "altitude_max firmware default");
    }

    #[test]
    fn navdata_age_rules() {
        let at = MapPoint::ORIGIN;
        assert_eq!(check(&cfg(), &flying(Some(249), 80), at, 0.3), None);
        assert_eq!(
            check(&cfg(), &flying(Some(250), 80), at, 0.3),
            Some(Override::Hover(Alert::NavdataStale { age_ms: 250 }))
        );
        assert_eq!(
            check(&cfg(), &flying(Some(2000), 80), at, 0.3),
            Some(Override::Hover(Alert::NavdataLost))
        );
        assert_eq!(
            check(&cfg(), &flying(None, 80), at, 0.3),
            Some(Override::Hover(Alert::NavdataLost))
        );
        // Stale navdata wins over a (possibly stale) battery reading.
        assert_eq!(
            check(&cfg(), &flying(Some(300), 5), at, 0.3),
            Some(Override::Hover(Alert::NavdataStale { age_ms: 300 }))
        );
        assert_eq!(navdata_health(&cfg(), Some(0)), NavdataHealth::Fresh);
        assert_eq!(
            navdata_health(&cfg(), Some(1999)),
            NavdataHealth::Stale(1999)
        );
    }

    #[test]
    fn battery_thresholds() {
        let away = MapPoint::new(3.0, -2.0);
        assert_eq!(check(&cfg(), &flying(Some(30), 16), away, 0.3), None);
        assert_eq!(
            check(&cfg(), &flying(Some(30), 15), away, 0.3),
            Some(Override::FlyHome(Alert::BatteryLow { pct: 15 }))
        );
        assert_eq!(
            check(&cfg(), &flying(Some(30), 15), MapPoint::new(0.2, 0.1), 0.3),
            Some(Override::Land(Alert::BatteryLow { pct: 15 })),
            "home: land"
        );
        let no_return = FailsafeConfig {
            return_home: false,
            ..cfg()
        };
        assert_eq!(
            check(&no_return, &flying(Some(30), 12), away, 0.3),
            Some(Override::Land(Alert::BatteryLow { pct: 12 }))
        );
        assert_eq!(
            check(&cfg(), &flying(Some(30), 10), away, 0.3),
            Some(Override::LandNow(Alert::BatteryCritical { pct: 10 }))
        );
        let landed = FlightInputs {
            flying: false,
            ..flying(Some(30), 5)
        };
        assert_eq!(
            check(&cfg(), &landed, away, 0.3),
            None,
            "nothing to do on the ground"
        );
    }

    #[test]
    fn take_off_needs_navdata_and_charge() {
        assert_eq!(may_take_off(&cfg(), &flying(Some(30), 16)), Ok(()));
        assert_eq!(
            may_take_off(&cfg(), &flying(Some(30), 15)),
            Err(Alert::BatteryLow { pct: 15 })
        );
        assert_eq!(
            may_take_off(&cfg(), &flying(None, 90)),
            Err(Alert::NavdataLost)
        );
    }

    #[test]
    fn only_stale_navdata_is_waited_out_and_only_until_it_would_be_lost() {
        let stale = Alert::NavdataStale { age_ms: 400 };
        assert!(take_off_waits(&cfg(), &stale, 0));
        assert!(take_off_waits(&cfg(), &stale, 1999));
        assert!(!take_off_waits(&cfg(), &stale, 2000));
        assert!(!take_off_waits(&cfg(), &Alert::NavdataLost, 0));
        assert!(!take_off_waits(&cfg(), &Alert::BatteryLow { pct: 15 }, 0));
    }

    fn pose(x: f64, y: f64, z: f64, psi: f64) -> Pose {
        Pose {
            x,
            y,
            z,
            psi_deg: psi,
        }
    }

    fn forward(pitch: f32) -> Pcmd {
        Pcmd {
            pitch,
            ..Pcmd::ZERO
        }
    }

    #[test]
    fn geofence_holds_at_the_square() {
        let ctl = ControlConfig::default();
        // 4 m north heading north: full forward (3 m/s for 1 s) would reach 7 m > 5 m.
        assert_eq!(
            geofence(&cfg(), &ctl, &pose(4.0, 0.0, 1.0, 0.0), &forward(-1.0)),
            Err(Alert::Geofence)
        );
        // A slow approach that stays inside is fine (0.25 · 3 m/s → 4.75 m).
        assert_eq!(
            geofence(&cfg(), &ctl, &pose(4.0, 0.0, 1.0, 0.0), &forward(-0.25)),
            Ok(())
        );
        // Backing away from the fence is fine, and so is turning.
        assert_eq!(
            geofence(&cfg(), &ctl, &pose(4.9, 0.0, 1.0, 0.0), &forward(1.0)),
            Ok(())
        );
        assert_eq!(
            geofence(
                &cfg(),
                &ctl,
                &pose(4.9, 0.0, 1.0, 0.0),
                &Pcmd {
                    yaw: 1.0,
                    ..Pcmd::ZERO
                }
            ),
            Ok(())
        );
        // Heading east at y = 4.5: right roll goes south (inside), forward goes east (out).
        let east = pose(0.0, 4.5, 1.0, 90.0);
        assert_eq!(
            geofence(
                &cfg(),
                &ctl,
                &east,
                &Pcmd {
                    roll: 1.0,
                    ..Pcmd::ZERO
                }
            ),
            Ok(())
        );
        assert_eq!(
            geofence(&cfg(), &ctl, &east, &forward(-0.5)),
            Err(Alert::Geofence)
        );
        // Drifted outside: coming back is allowed, going further is not.
        let out = pose(-5.5, 0.0, 1.0, 180.0);
        assert_eq!(
            geofence(&cfg(), &ctl, &out, &forward(1.0)),
            Ok(()),
            "backwards = north = inside"
        );
        assert_eq!(
            geofence(&cfg(), &ctl, &out, &forward(-0.1)),
            Err(Alert::Geofence)
        );
    }

    #[test]
    fn geofence_altitude_and_radius() {
        let ctl = ControlConfig::default();
        let up = Pcmd {
            gaz: 1.0,
            ..Pcmd::ZERO
        };
        assert_eq!(
            geofence(&cfg(), &ctl, &pose(0.0, 0.0, 2.5, 0.0), &up),
            Err(Alert::Geofence)
        );
        assert_eq!(
            geofence(&cfg(), &ctl, &pose(0.0, 0.0, 1.5, 0.0), &up),
            Ok(())
        );
        let round = FailsafeConfig {
            fence_half_side_m: None,
            fence_radius_m: Some(2.0),
            ..cfg()
        };
        let diagonal = pose(1.2, 1.2, 1.0, 45.0); // 1.70 m out, heading outward
        assert_eq!(
            geofence(&round, &ctl, &diagonal, &forward(-0.2)),
            Err(Alert::Geofence)
        );
        assert_eq!(
            geofence(&cfg(), &ctl, &diagonal, &forward(-0.2)),
            Ok(()),
            "inside the square"
        );
    }

    #[test]
    fn alerts_read_well() {
        assert_eq!(
            Alert::NavdataStale { age_ms: 300 }.to_string(),
            "navdata 300 ms old: hovering"
        );
        let json = serde_json::to_string(&Alert::BatteryLow { pct: 14 }).unwrap();
        assert_eq!(json, r#"{"alert":"battery_low","pct":14}"#);
    }
}
