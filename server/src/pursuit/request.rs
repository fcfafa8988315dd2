//! What the station asks of the pursuit core (architecture.md §3): one typed request per
//! question or change, each with a typed answer. The core is owned by the loop thread, so a
//! request travels to it through the loop's forwarder and runs between two ticks, in arrival
//! order with the commands; the answer comes back on a oneshot channel. Answers are small
//! copies (a summary, the template, a decimated path): anything heavy made from them — a PNG,
//! the map drawing, the photo's GHD — happens off the loop thread (gcs.md §5).

use std::sync::Arc;

use opencv::core::{Mat, Rect};
use opencv::prelude::*;
use pursuit_drone::autopilot::FlightConfig;
use pursuit_drone::command::{Command, Waypoint};
use pursuit_drone::mapping::{MapConfig, MapPoint, MapScene, Pose, TrackPoint};
use pursuit_drone::video::DISPLAY_WIDTH;
use pursuit_vision::acquire::{AcquireConfig, PhotoTarget};
use pursuit_vision::ghd::Parts;
use tokio::sync::oneshot;

use super::core::{Acquirer, CoreError, PursuitCore};

/// Where a request's answer goes.
pub type Reply<T> = oneshot::Sender<T>;

/// The photo target as the API shows it (no images).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSummary {
    /// GHD's probability for the person (vision.md §2.3).
    pub probability: f64,
    /// Template size, px (width, height).
    pub template_size: (i32, i32),
    /// Where the template was cut from, photo pixels.
    pub square: Rect,
    /// GHD's part boxes, photo pixels.
    pub parts: Parts,
}

impl TargetSummary {
    fn of(t: &PhotoTarget) -> Self {
        Self {
            probability: t.probability,
            template_size: (t.template.cols(), t.template.rows()),
            square: t.square,
            parts: t.parts,
        }
    }
}

/// What [`CoreRequest::InstallTarget`] answers: the new target and a copy of its template
/// (a mail reply attaches it).
#[derive(Debug)]
pub struct InstalledTarget {
    /// The installed target.
    pub summary: TargetSummary,
    /// A copy of its template (BGR).
    pub template: opencv::Result<Mat>,
}

/// What the trajectory map shows (drone.md §4.3), copied off the loop to be drawn elsewhere.
#[derive(Debug, Clone)]
pub struct MapSnapshot {
    /// The map's configuration.
    pub cfg: MapConfig,
    /// The decimated path.
    pub path: Vec<MapPoint>,
    /// The drone's pose.
    pub drone: Option<Pose>,
    /// Where the control law wants the drone.
    pub intended: Option<MapPoint>,
    /// The target's estimated position.
    pub target: Option<MapPoint>,
    /// The search route.
    pub waypoints: Vec<Waypoint>,
    /// The camera's horizontal field of view, degrees.
    pub fov_deg: f64,
}

impl MapSnapshot {
    /// The scene to draw.
    pub fn scene(&self) -> MapScene<'_> {
        MapScene {
            path: &self.path,
            drone: self.drone,
            intended: self.intended,
            target: self.target,
            waypoints: &self.waypoints,
            fov_deg: self.fov_deg,
        }
    }

    /// The map of `core`'s pilot with at most `points` path points.
    pub fn of<A: Acquirer>(core: &PursuitCore<A>, points: usize) -> Self {
        let pilot = core.pilot();
        let path = pilot.trajectory().decimated(points);
        let scene = pilot.map_scene(&path, f64::from(DISPLAY_WIDTH));
        Self {
            cfg: pilot.config().map,
            drone: scene.drone,
            intended: scene.intended,
            target: scene.target,
            waypoints: scene.waypoints.to_vec(),
            fov_deg: scene.fov_deg,
            path,
        }
    }
}

/// One request to the core.
pub enum CoreRequest<A> {
    /// The photo analyser and its configuration: an upload's GHD runs off the loop thread.
    PhotoAnalyser(Reply<(Arc<A>, AcquireConfig)>),
    /// Replace the target by one extracted (off the loop) from `photo`; the old lock is dropped.
    InstallTarget {
        /// The extracted target.
        target: Box<PhotoTarget>,
        /// The photo it came from (BGR, as analysed).
        photo: Mat,
        /// The installed target.
        reply: Reply<InstalledTarget>,
    },
    /// The current target, if any.
    Target(Reply<Option<TargetSummary>>),
    /// A copy of the current template (BGR), if any.
    Template(Reply<Option<Mat>>),
    /// Forget the target: nothing is tracked any more.
    ClearTarget(Reply<()>),
    /// Track candidate `candidate` of the last acquisition (a tap on the video).
    Select {
        /// The candidate id from the telemetry.
        candidate: u32,
        /// Whether it was selected.
        reply: Reply<Result<(), CoreError>>,
    },
    /// The path points recorded after sequence number `since`.
    Trajectory {
        /// The last sequence number the asker has (`None`: all).
        since: Option<u64>,
        /// The points.
        reply: Reply<Vec<TrackPoint>>,
    },
    /// A snapshot of the map with at most `points` path points.
    Map {
        /// Path points at most.
        points: usize,
        /// The snapshot.
        reply: Reply<MapSnapshot>,
    },
    /// The flight configuration in force (map size, field of view, key table).
    FlightConfig(Reply<FlightConfig>),
    /// Use this calibrated focal length from now on (drone.md §4.2).
    SetFocalPx {
        /// Focal length, px.
        focal_px: f64,
        /// Done.
        reply: Reply<()>,
    },
}

impl<A: Acquirer> CoreRequest<A> {
    /// Answers the request with `core` at loop time `now_ms`. An asker that went away (its
    /// HTTP request was cancelled) simply gets no answer: the change still happened.
    pub fn run(self, core: &mut PursuitCore<A>, now_ms: u64) {
        match self {
            CoreRequest::PhotoAnalyser(reply) => drop(reply.send(core.photo_analyser())),
            CoreRequest::InstallTarget {
                target,
                photo,
                reply,
            } => {
                let installed = core.install_target(*target, photo);
                drop(reply.send(InstalledTarget {
                    summary: TargetSummary::of(installed),
                    template: installed.template.try_clone(),
                }));
            }
            CoreRequest::Target(reply) => drop(reply.send(core.target().map(TargetSummary::of))),
            CoreRequest::Template(reply) => {
                let copy = core.target().and_then(|t| t.template.try_clone().ok());
                drop(reply.send(copy));
            }
            CoreRequest::ClearTarget(reply) => {
                core.clear_target();
                let _ = reply.send(());
            }
            CoreRequest::Select { candidate, reply } => {
                let cmd = Command::SelectCandidate { candidate };
                drop(reply.send(core.on_command(&cmd, now_ms).map(drop)));
            }
            CoreRequest::Trajectory { since, reply } => {
                drop(reply.send(core.pilot().trajectory().since(since).to_vec()));
            }
            CoreRequest::Map { points, reply } => {
                drop(reply.send(MapSnapshot::of(core, points)));
            }
            CoreRequest::FlightConfig(reply) => drop(reply.send(*core.pilot().config())),
            CoreRequest::SetFocalPx { focal_px, reply } => {
                core.set_focal_px(focal_px);
                let _ = reply.send(());
            }
        }
    }
}
