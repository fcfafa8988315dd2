//! The telemetry message of `/ws` and `GET /api/state` (gcs.md §1.1).
//!
//! Every field is always present; what is not known yet is `null` (or an empty
//! list), so a client never has to test for a missing key. One message combines
//! what the link knows (flight state, battery, navdata, link health: the latest
//! navdata packet and [`LinkHealth`]) with what the pursuit loop published last
//! ([`PursuitStatus`]: mode, armed, map position, target, candidates, motion,
//! waypoints, failsafe alerts, its frame counter). [`Telemetry::from_loop`] is the
//! only place that assembles it: the `/ws` publisher and the HUD both use it.

use pursuit_drone::command::{AutopilotMode, Waypoint};
use pursuit_drone::control::Motion;
use pursuit_drone::link::LinkHealth;
use pursuit_drone::protocol::navdata::Navdata;
use serde::{Deserialize, Serialize};

pub use crate::pursuit::status::Recording;
use crate::pursuit::status::{PursuitStatus, TargetStatus};

/// Flight state names of gcs.md §1.1.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, utoipa::ToSchema)]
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
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct LinkTelemetry {
    /// Age of the latest navdata, ms.
    pub navdata_age_ms: Option<u64>,
    /// Decoded video frames per second.
    pub video_fps: Option<f64>,
    /// Navdata packets lost, percent.
    pub loss_pct: Option<f64>,
}

/// `navdata` of gcs.md §1.1, SI units.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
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

/// `mode` of gcs.md §1.1: `manual` while the autopilot is disarmed, else its mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, utoipa::ToSchema)]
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

impl Mode {
    /// The mode shown for an autopilot in `mode`, armed or not.
    pub fn of(mode: AutopilotMode, armed: bool) -> Mode {
        match (armed, mode) {
            (false, _) => Mode::Manual,
            (true, AutopilotMode::Standby) => Mode::Standby,
            (true, AutopilotMode::Sentry) => Mode::Sentry,
            (true, AutopilotMode::Search) => Mode::Search,
        }
    }
}

/// `pos` of gcs.md §1.1: the loop's dead-reckoned map position, m (drone.md §4.3).
pub type Position = crate::pursuit::status::Position;

/// One entry of `candidates` (gcs.md §1.1 `{"id", "box", "score"}`, vision.md §4).
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct Candidate {
    /// The id `POST /api/target/select` takes.
    pub id: usize,
    /// Person box `[x, y, w, h]`, frame pixels.
    #[serde(rename = "box")]
    pub bbox: [i32; 4],
    /// Template test probability P (vision.md §3.1).
    pub score: f64,
    /// Whether it passes the acquisition test (vision.md §4: P ≥ T₂, saliency and, in the
    /// station's test, the colour overlap).
    pub passes: bool,
}

/// The loop's own counters (not in gcs.md §1.1; scripts and tests watch them).
#[derive(Debug, Clone, PartialEq, Default, Serialize, utoipa::ToSchema)]
pub struct LoopTelemetry {
    /// Frames the pursuit loop has processed.
    pub frames: u64,
    /// Ticks without a frame (video stalled).
    pub idle_ticks: u64,
    /// The order sent on the last tick (`takeoff`, `land`, `emergency`, `hover`, `move`).
    pub order: &'static str,
    /// Whether a photo target is set.
    pub has_target: bool,
    /// The last vision failure, when the last frame had one.
    pub vision_error: Option<String>,
}

/// One telemetry message (gcs.md §1.1).
#[derive(Debug, Clone, PartialEq, Default, Serialize, utoipa::ToSchema)]
pub struct Telemetry {
    /// Seconds since the station started.
    pub t: f64,
    /// Flight state; `null` before the first navdata.
    pub state: Option<FlightState>,
    /// `manual` while disarmed, else the autopilot mode.
    pub mode: Mode,
    /// The autopilot mode selected (armed or not; `G` cycles it).
    pub autopilot_mode: AutopilotMode,
    /// Whether the autopilot is armed.
    pub armed: bool,
    /// Battery, percent.
    pub battery: Option<u32>,
    /// Navdata values.
    pub navdata: NavTelemetry,
    /// Map position.
    pub pos: Position,
    /// Heading, degrees clockwise from north in [0, 360); `null` before the first navdata.
    pub heading_deg: Option<f64>,
    /// The tracked target (`null` while none is locked).
    pub target: Option<TargetStatus>,
    /// People seen by the last acquisition, with their scores.
    pub candidates: Vec<Candidate>,
    /// Control-law outputs u_z, u_γ, u_x of the last tick.
    pub motion: Motion,
    /// Search route.
    pub waypoints: Vec<Waypoint>,
    /// Link health.
    pub link: LinkTelemetry,
    /// Recording flags.
    pub recording: Recording,
    /// Human-readable warnings, most important first (failsafes, then the link).
    pub alerts: Vec<String>,
    /// The loop's counters.
    #[serde(rename = "loop")]
    pub pursuit_loop: LoopTelemetry,
    /// The email trigger (gcs.md §3); filled in by the publisher.
    pub mail: crate::mail::status::MailTelemetry,
}

impl Telemetry {
    /// The message for time `t` from the latest navdata (if any), link health and the loop's
    /// last status; `stale_ms` is the navdata age that raises the "navdata stale" alert
    /// (drone.md §4.7).
    pub fn from_loop(
        t: f64,
        nav: Option<&NavSample>,
        link: LinkTelemetry,
        status: &PursuitStatus,
        stale_ms: u64,
    ) -> Telemetry {
        let mut alerts = status.alerts.clone();
        alerts.extend(link_alerts(nav, link, stale_ms));
        Telemetry {
            t,
            state: nav.and_then(|n| FlightState::from_ctrl_major(n.ctrl_major, n.emergency)),
            mode: Mode::of(status.mode, status.armed),
            autopilot_mode: status.mode,
            armed: status.armed,
            battery: nav.map(|n| n.battery_pct),
            navdata: nav.map(nav_values).unwrap_or_default(),
            pos: status.pos,
            heading_deg: nav
                .map(|n| (f64::from(n.theta_phi_psi_mdeg[2]) / 1000.0).rem_euclid(360.0)),
            target: status.target.clone(),
            candidates: status
                .candidates
                .iter()
                .map(|c| Candidate {
                    id: c.id,
                    bbox: c.bbox,
                    score: c.p,
                    passes: c.passes,
                })
                .collect(),
            motion: status.motion,
            waypoints: status.waypoints.clone(),
            link,
            recording: status.recording,
            alerts,
            pursuit_loop: LoopTelemetry {
                frames: status.frames,
                idle_ticks: status.idle_ticks,
                order: status.order,
                has_target: status.has_target,
                vision_error: status.vision_error.clone(),
            },
            mail: crate::mail::status::MailTelemetry::default(),
        }
    }

    /// [`Telemetry::from_loop`] from the raw navdata packet and link health snapshot.
    pub fn from_link_and_loop(
        t: f64,
        navdata: Option<&Navdata>,
        health: &LinkHealth,
        status: &PursuitStatus,
        stale_ms: u64,
    ) -> Telemetry {
        let nav = navdata.map(nav_sample);
        Self::from_loop(t, nav.as_ref(), link_values(health), status, stale_ms)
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

/// The demo-block values and state bits the telemetry shows (drone.md §1.2).
pub fn nav_sample(n: &Navdata) -> NavSample {
    let demo = n.demo().unwrap_or_default();
    NavSample {
        ctrl_major: u32::from(demo.ctrl_state.major),
        battery_pct: demo.battery_pct,
        altitude_mm: demo.altitude_mm,
        v_mm_s: [demo.vx, demo.vy, demo.vz],
        theta_phi_psi_mdeg: [demo.theta_mdeg, demo.phi_mdeg, demo.psi_mdeg],
        emergency: n.state.emergency(),
        battery_low: n.state.battery_low(),
        com_lost: n.state.communication_lost(),
    }
}

/// Link health as shown: `null` until the first navdata / frame arrived.
pub fn link_values(h: &LinkHealth) -> LinkTelemetry {
    LinkTelemetry {
        navdata_age_ms: h.navdata_age_ms,
        video_fps: h.video_age_ms.map(|_| h.video_fps),
        loss_pct: h.navdata_age_ms.map(|_| h.navdata_loss_pct),
    }
}

fn link_alerts(nav: Option<&NavSample>, link: LinkTelemetry, stale_ms: u64) -> Vec<String> {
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

    fn status() -> PursuitStatus {
        PursuitStatus {
            frames: 42,
            idle_ticks: 1,
            order: "hover",
            mode: AutopilotMode::Search,
            armed: true,
            has_target: true,
            target: None,
            candidates: Vec::new(),
            motion: Motion {
                u_z: 0.1,
                u_gamma: -0.2,
                u_x: 0.3,
            },
            waypoints: vec![Waypoint {
                x: 1.0,
                y: 2.0,
                r: 0.5,
            }],
            pos: Position {
                x: 0.5,
                y: -0.5,
                z: 1.0,
            },
            heading_deg: 270.0,
            alerts: vec!["geofence: hovering".into()],
            vision_error: None,
            recording: Recording {
                video: true,
                trajectory: false,
            },
        }
    }

    fn disarmed() -> PursuitStatus {
        PursuitStatus {
            armed: false,
            alerts: Vec::new(),
            ..status()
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
        let json = serde_json::to_value(Telemetry::from_loop(
            0.5,
            None,
            LinkTelemetry::default(),
            &disarmed(),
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
        assert!(json["heading_deg"].is_null());
        assert_eq!(json["mode"], "manual", "disarmed = manual");
        assert_eq!(json["autopilot_mode"], "search");
        assert_eq!(json["alerts"][0], "no navdata from the drone");
        assert_eq!(json["loop"]["frames"], 42);
    }

    #[test]
    fn navdata_is_converted_to_si_units() {
        let msg = Telemetry::from_loop(1.0, Some(&hovering()), fresh(), &disarmed(), 250);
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
        let msg = Telemetry::from_loop(2.0, Some(&nav), link, &disarmed(), 250);
        assert_eq!(msg.state, Some(FlightState::Emergency));
        assert_eq!(msg.alerts.len(), 3, "{:?}", msg.alerts);
        assert!(msg.alerts[0].starts_with("navdata stale"));
        assert!(!msg.link_up(250));
    }

    #[test]
    fn the_loop_status_fills_the_pursuit_fields() {
        let msg = Telemetry::from_loop(3.0, Some(&hovering()), fresh(), &status(), 250);
        let json = serde_json::to_value(&msg).unwrap();
        assert_eq!(json["mode"], "search", "armed: the autopilot's mode");
        assert_eq!(json["armed"], true);
        assert_eq!(
            json["pos"],
            serde_json::json!({"x": 0.5, "y": -0.5, "z": 1.0})
        );
        assert_eq!(json["motion"]["u_x"], 0.3);
        assert_eq!(json["waypoints"][0]["r"], 0.5);
        assert_eq!(
            msg.alerts,
            vec!["geofence: hovering".to_owned()],
            "failsafe alerts first"
        );
        assert_eq!(json["loop"]["order"], "hover");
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
