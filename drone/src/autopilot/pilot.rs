//! The flight logic assembled for the pursuit loop (drone.md §4): one [`Pilot`] per mission.
//!
//! The loop drains its command channel into [`Pilot::commands`] (arbitration included), then
//! calls [`Pilot::tick`] once per navdata/frame with the navdata as [`FlightInputs`] and what
//! vision saw as [`Perception`], and sends the single [`Order`] it returns to the link (the
//! link is latest-wins, so exactly one order per tick). Priorities, strongest first: a flight
//! action commanded this tick (emergency > land now > the rest, by arbitration), the failsafes
//! (stale navdata → hover, battery → home and land / land now), then the autopilot when armed,
//! else manual input (held keys, then a map-click / MOV destination); the geofence finally
//! replaces any motion that would cross the fence by a hover.

use serde::{Deserialize, Serialize};

use super::{
    step, validate_route, AutopilotConfig, AutopilotInputs, AutopilotState, Event, Guidance,
    RouteError,
};
use crate::command::{arbitrate, Camera, Command, FlightAction, Recording, Waypoint};
use crate::control::{
    self, ControlConfig, FlightInputs, Motion, Pcmd, TargetHeight, TargetObservation,
};
use crate::failsafe::{self, Alert, FailsafeConfig, Override};
use crate::manual::{HeldKeys, HeldStick, KeyEffect, ManualConfig};
use crate::mapping::{self, DeadReckoning, MapConfig, MapPoint, MapScene, Pose, Trajectory};

/// Every flight-logic setting, one section each (gcs.md §1.2: `PURSUIT_CONTROL__SURGE_CAP_MPS`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct FlightConfig {
    /// Control law and navigation (drone.md §4.1, §4.3).
    pub control: ControlConfig,
    /// Manual keys (§4.5).
    pub manual: ManualConfig,
    /// Autopilot modes (§4.4).
    pub autopilot: AutopilotConfig,
    /// Failsafes (§4.7).
    pub failsafe: FailsafeConfig,
    /// Mapping (§4.3).
    pub map: MapConfig,
}

/// What vision reports for this tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Perception {
    /// A target template exists.
    pub has_template: bool,
    /// The target acquired / tracked in this frame, if it is.
    pub target: Option<TargetObservation>,
}

/// The one link command of a tick (maps 1:1 onto `drone::link::LinkCommand`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Order {
    /// REF take-off.
    Takeoff,
    /// REF land (also land now).
    Land,
    /// REF emergency toggle: sent once, on the tick of the command.
    Emergency,
    /// PCMD hover.
    Hover,
    /// PCMD with these values.
    Move(Pcmd),
}

/// A command's effect outside flight, for the loop to carry out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Effect {
    /// Switch the camera (`None` = toggle).
    Camera(Option<Camera>),
    /// Switch a recording (`on: None` = toggle).
    Record {
        /// Which recording.
        what: Recording,
        /// New state, or toggle.
        on: Option<bool>,
    },
    /// Track this candidate.
    SelectCandidate(u32),
}

/// Why a command was refused (nothing changed).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PilotError {
    /// The waypoint route is invalid.
    #[error(transparent)]
    Route(#[from] RouteError),
    /// A move / goto coordinate is NaN or infinite.
    #[error("move/goto coordinates must be finite numbers")]
    NotFinite,
    /// A stick value is NaN or infinite.
    #[error("stick values must be finite numbers in [-1, 1]")]
    StickNotFinite,
}

/// The target's estimated place (telemetry `target.distance_m`, the map's target marker).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetEstimate {
    /// D, m (§4.1).
    pub distance_m: f64,
    /// Map position (§4.3).
    pub position: MapPoint,
}

/// The result of one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct TickOutput {
    /// What to send to the link.
    pub order: Order,
    /// u_z, u_γ, u_x behind a pursuit / navigation order (zero otherwise), for the HUD.
    pub motion: Motion,
    /// Failsafe alerts raised this tick.
    pub alerts: Vec<Alert>,
    /// The target's estimate, when seen.
    pub target: Option<TargetEstimate>,
    /// Where the drone is being sent (map click / MOV goal, waypoint, home), if anywhere —
    /// the map's intended position.
    pub intended: Option<MapPoint>,
}

/// How long the parts of the last [`Pilot::tick`] took. Why it is measured here: `pursuit bench
/// pipeline` (docs/evaluation.md) reports the station's own mapping and control time per frame,
/// and only the tick knows where one ends and the other begins (two clock reads a tick).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TickTimes {
    /// Dead reckoning, the trajectory point and the target's map position (drone.md §4.3).
    pub mapping: std::time::Duration,
    /// The autopilot step, the control law and the failsafes (drone.md §4.1, §4.7).
    pub control: std::time::Duration,
}

/// The mission's flight state.
#[derive(Debug, Clone)]
pub struct Pilot {
    cfg: FlightConfig,
    autopilot: AutopilotState,
    keys: HeldKeys,
    stick: HeldStick,
    goal: Option<MapPoint>,
    route: Vec<Waypoint>,
    height: TargetHeight,
    dr: DeadReckoning,
    trajectory: Trajectory,
    pending: Option<FlightAction>,
    /// Since when (drone ms) the pending take-off has waited for fresh navdata.
    takeoff_wait: Option<u64>,
    last: FlightInputs,
    seen: Perception,
    drawn: (Option<MapPoint>, Option<MapPoint>),
    times: TickTimes,
}

impl Pilot {
    /// A landed, disarmed pilot at the map origin.
    pub fn new(cfg: FlightConfig) -> Self {
        Self {
            autopilot: AutopilotState::new(&cfg.autopilot),
            keys: HeldKeys::new(),
            stick: HeldStick::default(),
            goal: None,
            route: Vec::new(),
            height: TargetHeight::new(&cfg.control),
            dr: DeadReckoning::new(),
            trajectory: Trajectory::new(&cfg.map),
            pending: None,
            takeoff_wait: None,
            last: FlightInputs::default(),
            seen: Perception::default(),
            drawn: (None, None),
            times: TickTimes::default(),
            cfg,
        }
    }

    /// The settings.
    pub fn config(&self) -> &FlightConfig {
        &self.cfg
    }
    /// The autopilot's state (armed, mode, phase).
    pub fn autopilot(&self) -> &AutopilotState {
        &self.autopilot
    }
    /// The dead-reckoned pose.
    pub fn pose(&self) -> Pose {
        self.dr.pose()
    }
    /// The flown path.
    pub fn trajectory(&self) -> &Trajectory {
        &self.trajectory
    }
    /// The search route.
    pub fn route(&self) -> &[Waypoint] {
        &self.route
    }
    /// The manual map-click / MOV destination, if any (the map's intended position).
    pub fn goal(&self) -> Option<MapPoint> {
        self.goal
    }
    /// The current target height estimate H_T, m.
    pub fn target_height_m(&self) -> f64 {
        self.height.height_m()
    }
    /// The map of drone.md §4.3 as of the last tick, drawing `path` (e.g.
    /// `self.trajectory().decimated(500)`), for `mapping::render_png` or a canvas.
    pub fn map_scene<'a>(&'a self, path: &'a [MapPoint], frame_w: f64) -> MapScene<'a> {
        MapScene {
            path,
            drone: Some(self.dr.pose()),
            intended: self.drawn.0,
            target: self.drawn.1,
            waypoints: &self.route,
            fov_deg: mapping::horizontal_fov_deg(frame_w, self.cfg.control.focal_px),
        }
    }

    /// Sets the focal length after a calibration (§4.2).
    pub fn set_focal_px(&mut self, focal_px: f64) {
        self.cfg.control.focal_px = focal_px;
    }

    /// Applies the commands received during one tick, after arbitration (land now and
    /// emergency win), in order; one result per applied command.
    pub fn commands(
        &mut self,
        cmds: Vec<Command>,
        now_ms: u64,
    ) -> Vec<Result<Option<Effect>, PilotError>> {
        arbitrate(cmds)
            .iter()
            .map(|c| self.command(c, now_ms))
            .collect()
    }

    /// Applies one command at `now_ms`. Manual input disarms the autopilot; a refused command
    /// changes nothing.
    pub fn command(&mut self, cmd: &Command, now_ms: u64) -> Result<Option<Effect>, PilotError> {
        match cmd {
            Command::Key { key, down } => {
                let edge = self.keys.event(&self.cfg.manual, *key, *down, now_ms);
                return match key.effect(self.last.flying) {
                    KeyEffect::Motion(..) if *down => {
                        self.goal = None;
                        self.autopilot_event(Event::ManualOverride);
                        Ok(None)
                    }
                    KeyEffect::Once(once) if edge => self.command(&once, now_ms),
                    _ => Ok(None),
                };
            }
            Command::Stick {
                roll,
                pitch,
                gaz,
                yaw,
            } => {
                let pcmd = Pcmd {
                    roll: *roll,
                    pitch: *pitch,
                    gaz: *gaz,
                    yaw: *yaw,
                };
                self.stick
                    .event(pcmd, now_ms)
                    .ok_or(PilotError::StickNotFinite)?;
                if !cmd.is_stick_release() {
                    self.goal = None;
                }
            }
            Command::Flight { action } => self.flight(*action),
            Command::Move { dx, dy } => {
                let p = self.dr.pose();
                self.goal = Some(finite(p.x + dx, p.y + dy)?);
            }
            Command::Goto { x, y } => self.goal = Some(finite(*x, *y)?),
            Command::Waypoints { waypoints } => {
                validate_route(waypoints)?;
                self.route.clone_from(waypoints);
            }
            Command::Record { what, on } => {
                return Ok(Some(Effect::Record {
                    what: *what,
                    on: *on,
                }))
            }
            Command::Camera { camera } => return Ok(Some(Effect::Camera(*camera))),
            Command::SelectCandidate { candidate } => {
                return Ok(Some(Effect::SelectCandidate(*candidate)))
            }
            Command::Autopilot { .. } | Command::CycleMode => {}
        }
        if let Some(event) = Event::from_command(cmd) {
            self.autopilot_event(event);
        }
        Ok(None)
    }

    fn flight(&mut self, action: FlightAction) {
        if self.pending != Some(FlightAction::Emergency) {
            self.pending = Some(action);
            self.takeoff_wait = None;
        }
        if action != FlightAction::Takeoff {
            self.goal = None;
        }
        if matches!(action, FlightAction::LandNow | FlightAction::Emergency) {
            self.keys.clear();
            self.stick.clear();
        }
    }

    /// The autopilot's view of the latest tick (commands between ticks use it too).
    fn autopilot_inputs(&self) -> AutopilotInputs<'_> {
        let seen = &self.seen;
        AutopilotInputs {
            now_ms: self.last.t_ms,
            flying: self.last.flying,
            has_template: seen.has_template,
            target_visible: seen.target.is_some(),
            position: self.dr.pose().point(),
            waypoints: &self.route,
        }
    }

    /// Feeds an event to the autopilot; its flight actions (land now, emergency) are already
    /// carried by the command that caused the event.
    fn autopilot_event(&mut self, event: Event) {
        let inputs = self.autopilot_inputs();
        self.autopilot = step(&self.cfg.autopilot, &self.autopilot, event, &inputs).0;
    }

    /// One loop tick: integrate navdata, run the autopilot, apply the failsafes and the fence.
    pub fn tick(&mut self, inputs: &FlightInputs, seen: &Perception) -> TickOutput {
        let start = std::time::Instant::now();
        self.last = *inputs;
        self.seen = *seen;
        let pose = self.dr.step(&self.cfg.map, inputs);
        self.trajectory.record(inputs.t_ms, &pose);
        let target = self.estimate(&pose, seen);
        let mapped = std::time::Instant::now();
        self.keys.expire(&self.cfg.manual, inputs.t_ms);
        let (state, actions) = step(
            &self.cfg.autopilot,
            &self.autopilot,
            Event::Tick,
            &self.autopilot_inputs(),
        );
        self.autopilot = state;
        let mut out = TickOutput {
            order: Order::Hover,
            motion: Motion::ZERO,
            alerts: Vec::new(),
            target,
            intended: None,
        };
        out.order = match self.pending.take() {
            Some(FlightAction::Emergency) => Order::Emergency,
            Some(FlightAction::Land | FlightAction::LandNow) => Order::Land,
            Some(FlightAction::Hover) => Order::Hover,
            Some(FlightAction::Takeoff) => self.take_off(true, &mut out.alerts),
            None if actions.flight == Some(FlightAction::Takeoff) => {
                self.take_off(false, &mut out.alerts)
            }
            None => self.steer(actions.guidance, &pose, seen, &mut out),
        };
        if !matches!(out.order, Order::Emergency | Order::Land) {
            self.failsafes(&pose, &mut out);
        }
        if let Order::Move(pcmd) = out.order {
            if let Err(alert) =
                failsafe::geofence(&self.cfg.failsafe, &self.cfg.control, &pose, &pcmd)
            {
                out.order = Order::Hover;
                out.motion = Motion::ZERO;
                out.alerts.push(alert);
            }
        }
        self.drawn = (out.intended, out.target.map(|t| t.position));
        self.times = TickTimes {
            mapping: mapped - start,
            control: mapped.elapsed(),
        };
        out
    }

    /// How long the parts of the last tick took.
    pub fn tick_times(&self) -> TickTimes {
        self.times
    }

    /// Held keys plus the stick (each already bounded), clamped: the manual PCMD of this tick.
    fn manual_pcmd(&self) -> Pcmd {
        let (m, t) = (&self.cfg.manual, self.last.t_ms);
        let (k, s) = (self.keys.pcmd(m, t), self.stick.pcmd(m, t));
        Pcmd {
            roll: k.roll + s.roll,
            pitch: k.pitch + s.pitch,
            gaz: k.gaz + s.gaz,
            yaw: k.yaw + s.yaw,
        }
        .clamped()
    }

    /// Takes off when the failsafes allow it. A refused take-off the user `asked` for stays
    /// pending while [`failsafe::take_off_waits`] says so (drone.md §4.7): a Wi-Fi hiccup of a
    /// few hundred ms must not swallow the command, and a link that stays bad refuses it rather
    /// than taking off late. The autopilot's own take-off is asked again every tick anyway.
    fn take_off(&mut self, asked: bool, alerts: &mut Vec<Alert>) -> Order {
        let Err(alert) = failsafe::may_take_off(&self.cfg.failsafe, &self.last) else {
            self.takeoff_wait = None;
            return Order::Takeoff;
        };
        alerts.push(alert);
        let now = self.last.t_ms;
        let waited = now.saturating_sub(*self.takeoff_wait.get_or_insert(now));
        if asked && failsafe::take_off_waits(&self.cfg.failsafe, &alert, waited) {
            self.pending = Some(FlightAction::Takeoff);
        } else {
            self.takeoff_wait = None;
        }
        Order::Hover
    }

    fn steer(
        &mut self,
        guidance: Guidance,
        pose: &Pose,
        seen: &Perception,
        out: &mut TickOutput,
    ) -> Order {
        let c = &self.cfg.control;
        out.motion = match guidance {
            Guidance::Ground | Guidance::Hold => return Order::Hover,
            Guidance::Manual => {
                let keys = self.manual_pcmd();
                if keys != Pcmd::ZERO {
                    return Order::Move(keys);
                }
                let Some(goal) = self.goal else {
                    return Order::Hover;
                };
                let nav = c.navigate(pose.point(), pose.psi_deg, goal);
                if nav.arrived {
                    self.goal = None;
                    return Order::Hover;
                }
                out.intended = Some(goal);
                nav.motion
            }
            Guidance::FlyTo { to, radius_m } => {
                out.intended = Some(to);
                control::navigate(c, pose.point(), pose.psi_deg, to, radius_m).motion
            }
            Guidance::Pursue => {
                let Some(t) = seen.target else {
                    return Order::Hover;
                };
                self.height
                    .update(c, self.last.t_ms, pose.z, t.cy, t.frame_h);
                control::pursue(c, &t, pose.z, self.height.height_m()).motion
            }
        };
        Order::Move(out.motion.to_pcmd(c))
    }

    fn failsafes(&mut self, pose: &Pose, out: &mut TickOutput) {
        let c = &self.cfg.control;
        let Some(ov) = failsafe::check(
            &self.cfg.failsafe,
            &self.last,
            pose.point(),
            c.arrival_radius_m,
        ) else {
            return;
        };
        out.motion = Motion::ZERO;
        out.intended = None;
        let (order, alert) = match ov {
            Override::Hover(a) => (Order::Hover, a),
            Override::FlyHome(a) => {
                let nav = c.navigate(pose.point(), pose.psi_deg, MapPoint::ORIGIN);
                (out.motion, out.intended) = (nav.motion, Some(MapPoint::ORIGIN));
                (Order::Move(nav.motion.to_pcmd(c)), a)
            }
            Override::Land(a) | Override::LandNow(a) => (Order::Land, a),
        };
        if !matches!(ov, Override::Hover(_)) {
            // Battery: the mission is over; an armed autopilot must not take off again.
            self.goal = None;
            self.autopilot_event(Event::Disarm);
        }
        out.order = order;
        out.alerts.push(alert);
    }

    fn estimate(&self, pose: &Pose, seen: &Perception) -> Option<TargetEstimate> {
        let t = seen.target?;
        let f = self.cfg.control.focal_px;
        let distance_m = control::distance_m(f, self.height.height_m(), t.h_px)?;
        let position = mapping::target_position(pose, distance_m, t.cx, t.frame_w, f);
        Some(TargetEstimate {
            distance_m,
            position,
        })
    }
}

fn finite(x: f64, y: f64) -> Result<MapPoint, PilotError> {
    if x.is_finite() && y.is_finite() {
        Ok(MapPoint::new(x, y))
    } else {
        Err(PilotError::NotFinite)
    }
}
