//! What the loop publishes after every tick: the pursuit part of the telemetry message of
//! gcs.md §1.1 (`mode`, `armed`, `target`, `candidates`, `motion`, `waypoints`, `pos`,
//! `heading_deg`, `alerts`), plus the loop's frame counter.

use pursuit_drone::autopilot::{Order, TickOutput};
use pursuit_drone::command::{AutopilotMode, Waypoint};
use pursuit_drone::control::Motion;
use pursuit_vision::acquire::{xywh, ScoredCandidate};
use serde::{Deserialize, Serialize};

use super::core::{Acquirer, PursuitCore, Tracked};

/// `target` of gcs.md §1.1.
#[derive(Debug, Clone, PartialEq, Serialize, utoipa::ToSchema)]
pub struct TargetStatus {
    /// `[x, y, w, h]`, frame pixels.
    #[serde(rename = "box")]
    pub bbox: [i32; 4],
    /// TTT tier, `null` when lost.
    pub tier: Option<u8>,
    /// Combined probability P.
    pub p: f64,
    /// D, m, when the target is seen.
    pub distance_m: Option<f64>,
    /// Whether the target was found in the last frame.
    pub found: bool,
    /// Estimated map position `[x north, y east]`, m (drone.md §4.3), when seen: the UI's
    /// target marker.
    pub map: Option<[f64; 2]>,
}

/// One entry of `candidates` (vision.md §4: every person seen with its score).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateStatus {
    /// The id `POST /api/target/select` takes.
    pub id: usize,
    /// Person box `[x, y, w, h]`.
    #[serde(rename = "box")]
    pub bbox: [i32; 4],
    /// Template test probability P.
    pub p: f64,
    /// Whether it passes the acquisition test.
    pub passes: bool,
}

/// Map position `pos` (m, from take-off).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, utoipa::ToSchema)]
pub struct Position {
    /// North, m.
    pub x: f64,
    /// East, m.
    pub y: f64,
    /// Altitude, m.
    pub z: f64,
}

/// `recording` of gcs.md §1.1.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, utoipa::ToSchema)]
pub struct Recording {
    /// Annotated video is being recorded.
    pub video: bool,
    /// The trajectory is being recorded.
    pub trajectory: bool,
}

/// The loop's state after a tick.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PursuitStatus {
    /// Frames the loop has processed.
    pub frames: u64,
    /// Ticks without a frame (video stalled).
    pub idle_ticks: u64,
    /// The order sent to the link on the last tick (`takeoff`, `land`, `emergency`,
    /// `hover`, `move`).
    pub order: &'static str,
    /// Autopilot mode.
    pub mode: AutopilotMode,
    /// Whether the autopilot is armed.
    pub armed: bool,
    /// Whether a photo target is set.
    pub has_target: bool,
    /// The tracked target.
    pub target: Option<TargetStatus>,
    /// People seen by the last acquisition.
    pub candidates: Vec<CandidateStatus>,
    /// u_z, u_γ, u_x.
    pub motion: Motion,
    /// The search route.
    pub waypoints: Vec<Waypoint>,
    /// Dead-reckoned position.
    pub pos: Position,
    /// Heading ψ, degrees.
    pub heading_deg: f64,
    /// Alerts of the last tick.
    pub alerts: Vec<String>,
    /// The last vision failure, if the last frame had one.
    pub vision_error: Option<String>,
    /// What is being recorded (gcs.md §4), set by the loop task.
    pub recording: Recording,
}

/// The telemetry name of an order.
pub fn order_name(o: &Order) -> &'static str {
    match o {
        Order::Takeoff => "takeoff",
        Order::Land => "land",
        Order::Emergency => "emergency",
        Order::Hover => "hover",
        Order::Move(_) => "move",
    }
}

/// What a tick changes in the status.
pub struct TickView<'a> {
    /// The tick.
    pub tick: &'a TickOutput,
    /// The target in the frame (frame ticks only).
    pub tracked: Option<Tracked>,
    /// The candidates shown.
    pub candidates: &'a [ScoredCandidate],
    /// A vision failure.
    pub vision_error: Option<String>,
}

impl PursuitStatus {
    /// The status after `view` on `core`.
    pub fn new<A: Acquirer>(core: &PursuitCore<A>, idle_ticks: u64, view: TickView<'_>) -> Self {
        let pilot = core.pilot();
        let pose = pilot.pose();
        let ap = pilot.autopilot();
        Self {
            frames: core.frames(),
            idle_ticks,
            order: order_name(&view.tick.order),
            mode: ap.mode,
            armed: ap.phase != pursuit_drone::autopilot::Phase::Disarmed,
            has_target: core.target().is_some(),
            target: view.tracked.map(|t| TargetStatus {
                bbox: xywh(t.bbox),
                tier: t.tier.filter(|_| t.found),
                p: t.p,
                distance_m: view.tick.target.map(|e| e.distance_m),
                found: t.found,
                map: view.tick.target.map(|e| [e.position.x, e.position.y]),
            }),
            candidates: view
                .candidates
                .iter()
                .map(|c| CandidateStatus {
                    id: c.id,
                    bbox: xywh(c.person),
                    p: c.score.p,
                    passes: c.score.passes,
                })
                .collect(),
            motion: view.tick.motion,
            waypoints: pilot.route().to_vec(),
            pos: Position {
                x: pose.x,
                y: pose.y,
                z: pose.z,
            },
            heading_deg: pose.psi_deg,
            alerts: view.tick.alerts.iter().map(ToString::to_string).collect(),
            vision_error: view.vision_error,
            recording: Recording::default(),
        }
    }
}
