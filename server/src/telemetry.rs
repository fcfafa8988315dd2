//! The telemetry message of `/ws` and `GET /api/state` (gcs.md §1.1).
//!
//! Every field is always present; what is not known yet is `null` (or an empty
//! list), so a client never has to test for a missing key. The pieces that later
//! parts of the station fill (mode, armed, position, target, candidates,
//! motion, waypoints, recording) are here with their neutral values; the
//! station task fills what the link knows today: flight state, battery,
//! navdata and link health.

use serde::{Deserialize, Serialize};

/// Flight state names of gcs.md §1.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightState {
    /// On the ground, motors off.
    Landed,
    /// Climbing to the take-off height.
    TakingOff,
    /// Holding position.
    Hovering,
    /// Moving under commands.
    Flying,
    /// Descending to land.
    Landing,
    /// Motors cut (emergency state bit).
    Emergency,
}

impl FlightState {
    /// Maps the navdata `ctrl_state` major value (drone.md §1.2) and the
    /// emergency state bit to a state name; `None` for values with no meaning
    /// here (test mode, or out of range).
    pub fn from_ctrl_major(major: u32, emergency: bool) -> Option<FlightState> {
        if emergency {
            return Some(FlightState::Emergency);
        }
        match major {
            0..=2 => Some(FlightState::Landed),     // default, init, landed
            3 | 7 | 9 => Some(FlightState::Flying), // flying, go-to-fix, looping
            4 => Some(FlightState::Hovering),
            6 => Some(FlightState::TakingOff),
            8 => Some(FlightState::Landing),
            _ => None,
        }
    }

    /// Upper-case label for the HUD.
    pub fn label(self) -> &'static str {
        match self {
            FlightState::Landed => "LANDED",
            FlightState::TakingOff => "TAKING OFF",
            FlightState::Hovering => "HOVERING",
            FlightState::Flying => "FLYING",
            FlightState::Landing => "LANDING",
            FlightState::Emergency => "EMERGENCY",
        }
    }
}

/// Autopilot mode names of gcs.md §1.1 (drone.md §4.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// Flown by the operator; the autopilot is not in charge.
    #[default]
    Manual,
    /// Take off once a template exists, hover, acquire, pursue.
    Standby,
    /// Stay landed watching; take off once the target is acquired.
    Sentry,
    /// Patrol the waypoints until the target is acquired.
    Search,
}

/// The values the station takes from one navdata packet (demo block and state word).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NavSample {
    /// `ctrl_state` major (drone.md §1.2).
    pub ctrl_major: u32,
    /// Battery, percent.
    pub battery_pct: u32,
    /// Altitude, millimetres.
    pub altitude_mm: i32,
    /// Body-frame velocities, mm/s (vy positive = moving right).
    pub v_mm_s: [f32; 3],
    /// Pitch θ, roll φ, yaw ψ, milli-degrees.
    pub theta_phi_psi_mdeg: [f32; 3],
    /// State bit 31.
    pub emergency: bool,
    /// State bit 15.
    pub battery_low: bool,
    /// State bit 13.
    pub com_lost: bool,
}

/// Link health as shown to the user.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct LinkTelemetry {
    /// Age of the latest navdata, ms.
    pub navdata_age_ms: Option<u64>,
    /// Decoded video frames per second.
    pub video_fps: Option<f64>,
    /// Navdata packets lost, percent.
    pub loss_pct: Option<f64>,
}

/// `navdata` of gcs.md §1.1, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct NavTelemetry {
    /// Altitude, m.
    pub alt_m: Option<f64>,
    /// Forward speed, m/s.
    pub vx: Option<f64>,
    /// Rightward speed, m/s.
    pub vy: Option<f64>,
    /// Vertical speed, m/s.
    pub vz: Option<f64>,
    /// Yaw, degrees in (−180, 180].
    pub psi_deg: Option<f64>,
    /// Pitch, degrees.
    pub theta_deg: Option<f64>,
    /// Roll, degrees.
    pub phi_deg: Option<f64>,
}

/// `pos` of gcs.md §1.1: map position, m (filled by the mapping of the pursuit loop).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Position {
    /// North, m.
    pub x: Option<f64>,
    /// East, m.
    pub y: Option<f64>,
    /// Up, m.
    pub z: Option<f64>,
}

/// `motion` of gcs.md §1.1: the control-law outputs in [−1, 1] (drone.md §4.1).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Motion {
    /// Vertical.
    pub u_z: Option<f64>,
    /// Yaw.
    pub u_gamma: Option<f64>,
    /// Forward.
    pub u_x: Option<f64>,
}

/// `recording` of gcs.md §1.1.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Recording {
    /// Annotated video is being recorded.
    pub video: bool,
    /// The trajectory is being recorded.
    pub trajectory: bool,
}

/// One telemetry message (gcs.md §1.1).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Telemetry {
    /// Seconds since the station started.
    pub t: f64,
    /// Flight state; `null` before the first navdata.
    pub state: Option<FlightState>,
    /// Autopilot mode.
    pub mode: Mode,
    /// Whether the autopilot is armed.
    pub armed: bool,
    /// Battery, percent.
    pub battery: Option<u32>,
    /// Navdata values.
    pub navdata: NavTelemetry,
    /// Map position.
    pub pos: Position,
    /// Heading, degrees clockwise from north in [0, 360).
    pub heading_deg: Option<f64>,
    /// The tracked target (`null` while none).
    pub target: Option<serde_json::Value>,
    /// Acquisition candidates.
    pub candidates: Vec<serde_json::Value>,
    /// Control-law outputs.
    pub motion: Motion,
    /// Search route.
    pub waypoints: Vec<serde_json::Value>,
    /// Link health.
    pub link: LinkTelemetry,
    /// Recording flags.
    pub recording: Recording,
    /// Human-readable warnings, most important first.
    pub alerts: Vec<String>,
}

impl Telemetry {
    /// The message for time `t` from the latest navdata (if any) and link health;
    /// `stale_ms` is the navdata age that raises the "navdata stale" alert
    /// (drone.md §4.7).
    pub fn from_link(
        t: f64,
        nav: Option<&NavSample>,
        link: LinkTelemetry,
        stale_ms: u64,
    ) -> Telemetry {
        let mut msg = Telemetry {
            t,
            link,
            ..Telemetry::default()
        };
        if let Some(n) = nav {
            msg.state = FlightState::from_ctrl_major(n.ctrl_major, n.emergency);
            msg.battery = Some(n.battery_pct);
            msg.navdata = nav_values(n);
            msg.heading_deg = msg.navdata.psi_deg.map(|psi| psi.rem_euclid(360.0));
        }
        msg.alerts = alerts(nav, link, stale_ms);
        msg
    }

    /// Whether the link counts as up: navdata younger than `stale_ms`.
    pub fn link_up(&self, stale_ms: u64) -> bool {
        self.link.navdata_age_ms.is_some_and(|age| age <= stale_ms)
    }
}

/// mm → m, mm/s → m/s, milli-degrees → degrees (drone.md §1.2 demo block units).
fn nav_values(n: &NavSample) -> NavTelemetry {
    let [vx, vy, vz] = n.v_mm_s.map(|v| f64::from(v) / 1000.0);
    let [theta, phi, psi] = n.theta_phi_psi_mdeg.map(|a| f64::from(a) / 1000.0);
    NavTelemetry {
        alt_m: Some(f64::from(n.altitude_mm) / 1000.0),
        vx: Some(vx),
        vy: Some(vy),
        vz: Some(vz),
        psi_deg: Some(psi),
        theta_deg: Some(theta),
        phi_deg: Some(phi),
    }
}

fn alerts(nav: Option<&NavSample>, link: LinkTelemetry, stale_ms: u64) -> Vec<String> {
    let mut out = Vec::new();
    match (nav, link.navdata_age_ms) {
        (None, _) | (_, None) => out.push("no navdata from the drone".to_owned()),
        (Some(_), Some(age)) if age > stale_ms => out.push(format!("navdata stale ({age} ms)")),
        _ => {}
    }
    if let Some(n) = nav {
        if n.emergency {
            out.push("emergency: motors cut".to_owned());
        }
        if n.com_lost {
            out.push("drone reports lost communication".to_owned());
        }
        if n.battery_low {
            out.push(format!("battery low ({} %)", n.battery_pct));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hovering() -> NavSample {
        NavSample {
            ctrl_major: 4,
            battery_pct: 87,
            altitude_mm: 1020,
            v_mm_s: [150.0, -20.0, 0.0],
            theta_phi_psi_mdeg: [1000.0, -500.0, -90000.0],
            ..NavSample::default()
        }
    }

    fn fresh() -> LinkTelemetry {
        LinkTelemetry {
            navdata_age_ms: Some(20),
            video_fps: Some(30.0),
            loss_pct: Some(0.0),
        }
    }

    #[test]
    fn every_field_is_present_before_any_navdata() {
        let json = serde_json::to_value(Telemetry::from_link(
            0.5,
            None,
            LinkTelemetry::default(),
            250,
        ))
        .unwrap();
        for key in [
            "t",
            "state",
            "mode",
            "armed",
            "battery",
            "navdata",
            "pos",
            "heading_deg",
            "target",
            "candidates",
            "motion",
            "waypoints",
            "link",
            "recording",
            "alerts",
        ] {
            assert!(json.get(key).is_some(), "missing {key}");
        }
        assert!(json["state"].is_null() && json["battery"].is_null() && json["target"].is_null());
        assert!(json["navdata"]["alt_m"].is_null() && json["link"]["navdata_age_ms"].is_null());
        assert_eq!(json["mode"], "manual");
        assert_eq!(json["alerts"][0], "no navdata from the drone");
    }

    #[test]
    fn navdata_is_converted_to_si_units() {
        let msg = Telemetry::from_link(1.0, Some(&hovering()), fresh(), 250);
        assert_eq!(msg.state, Some(FlightState::Hovering));
        assert_eq!(msg.battery, Some(87));
        assert_eq!(msg.navdata.alt_m, Some(1.02));
        assert_eq!(msg.navdata.vx, Some(0.15));
        assert_eq!(msg.navdata.psi_deg, Some(-90.0));
        assert_eq!(
            msg.heading_deg,
            Some(270.0),
            "heading is psi wrapped to [0, 360)"
        );
        assert!(msg.alerts.is_empty(), "{:?}", msg.alerts);
        assert!(msg.link_up(250));
        assert_eq!(serde_json::to_value(&msg).unwrap()["state"], "hovering");
    }

    #[test]
    fn emergency_and_stale_link_raise_alerts() {
        let nav = NavSample {
            emergency: true,
            battery_low: true,
            ..hovering()
        };
        let link = LinkTelemetry {
            navdata_age_ms: Some(900),
            ..fresh()
        };
        let msg = Telemetry::from_link(2.0, Some(&nav), link, 250);
        assert_eq!(msg.state, Some(FlightState::Emergency));
        assert_eq!(msg.alerts.len(), 3, "{:?}", msg.alerts);
        assert!(msg.alerts[0].starts_with("navdata stale"));
        assert!(!msg.link_up(250));
    }

    #[test]
    fn ctrl_states_map_to_names() {
        let names: Vec<_> = (0..11)
            .map(|m| FlightState::from_ctrl_major(m, false))
            .collect();
        use FlightState::*;
        let expected = [
            Some(Landed),
            Some(Landed),
            Some(Landed),
            Some(Flying),
            Some(Hovering),
            None,
            Some(TakingOff),
            Some(Flying),
            Some(Landing),
            Some(Flying),
            None,
        ];
        assert_eq!(names, expected);
    }
}
