//! The transition table and [`step`].

use super::route::nearest_waypoint;
use super::{Actions, AutopilotConfig, AutopilotInputs, AutopilotState, Event, Guidance, Phase};
use crate::command::{AutopilotMode, FlightAction};
use crate::mapping::MapPoint;

/// A condition of the transition table, evaluated on the tick's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum When {
    /// The target is acquired / tracked in this frame.
    Visible,
    /// It is not.
    Hidden,
    /// A target template exists.
    Template,
    /// No target template exists.
    NoTemplate,
    /// No detection for `loss_timeout_ms` (§4.4: 4 s).
    LossTimedOut,
    /// Within the current waypoint's radius.
    Arrived,
    /// The current waypoint index is not in the route (empty or shortened route).
    OffRoute,
    /// The route has waypoints.
    HasRoute,
}

/// Where a rule leads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Then {
    /// Change phase.
    Go(Phase),
    /// Fly to the waypoint nearest to the drone ([`Phase::Returning`]); hover-and-look
    /// ([`Phase::Seeking`]) when the route is empty.
    Nearest,
    /// Continue the patrol with the next waypoint of the closed route.
    Next,
}

/// One row: in phase `from` (and `mode`, if given), when `when` holds, do `then`.
struct Rule {
    from: Phase,
    mode: Option<AutopilotMode>,
    when: When,
    then: Then,
}

const fn rule(from: Phase, mode: Option<AutopilotMode>, when: When, then: Then) -> Rule {
    Rule {
        from,
        mode,
        when,
        then,
    }
}

use AutopilotMode::{Search, Standby};
use Phase::{Lost, Patrolling, Pursuing, Returning, Seeking, Waiting, Watching};
use Then::{Go, Nearest, Next};

/// The tick transitions of drone.md §4.4, first match wins; no match = stay.
const RULES: &[Rule] = &[
    // Standby: take off as soon as a template exists (Seeking is airborne).
    rule(Waiting, None, When::Template, Go(Seeking)),
    rule(Seeking, Some(Standby), When::NoTemplate, Go(Waiting)),
    // Sentry: stay landed watching; take off only when the target is acquired.
    rule(Watching, None, When::Visible, Go(Pursuing)),
    // Acquisition while hovering.
    rule(Seeking, None, When::Visible, Go(Pursuing)),
    rule(Seeking, Some(Search), When::HasRoute, Nearest),
    // Pursuit; a lost target: standby/sentry hover and keep looking (§4.7, never chase a
    // stale box); search waits for the 4 s loss rule.
    rule(Pursuing, Some(Search), When::Hidden, Go(Lost)),
    rule(Pursuing, None, When::Hidden, Go(Seeking)),
    rule(Lost, None, When::Visible, Go(Pursuing)),
    rule(Lost, None, When::LossTimedOut, Nearest),
    // Search patrol: pursue on acquisition, else fly the closed route.
    rule(Returning, None, When::Visible, Go(Pursuing)),
    rule(Returning, None, When::OffRoute, Nearest),
    rule(Returning, None, When::Arrived, Next),
    rule(Patrolling, None, When::Visible, Go(Pursuing)),
    rule(Patrolling, None, When::OffRoute, Nearest),
    rule(Patrolling, None, When::Arrived, Next),
];

/// One step of the autopilot: the new state and what to do.
///
/// Land-now and emergency disarm and return their flight action; manual override and disarm
/// hand control back (guidance [`Guidance::Manual`]); arming enters the mode (standby: wait for
/// a template, sentry: watch from the ground, search: fly to the nearest waypoint); a tick
/// applies the first matching row of the transition table. Whenever the phase needs the drone
/// airborne and it is not, the action is a take-off and the drone holds until it flies.
pub fn step(
    cfg: &AutopilotConfig,
    state: &AutopilotState,
    event: Event,
    inputs: &AutopilotInputs<'_>,
) -> (AutopilotState, Actions) {
    let mut s = *state;
    if inputs.target_visible {
        s.last_seen_ms = Some(inputs.now_ms);
    }
    let mut flight = None;
    match event {
        Event::Tick => s = tick(cfg, s, inputs),
        Event::Arm(mode) => {
            s.mode = mode.unwrap_or(s.mode);
            s = enter(s, inputs);
        }
        Event::CycleMode => {
            s.mode = s.mode.next();
            if s.armed() {
                s = enter(s, inputs);
            }
        }
        Event::RouteChanged if matches!(s.phase, Returning | Patrolling) => {
            s = apply(s, Nearest, inputs);
        }
        Event::RouteChanged => {}
        Event::Disarm | Event::ManualOverride => s.phase = Phase::Disarmed,
        Event::LandNow => {
            s.phase = Phase::Disarmed;
            flight = Some(FlightAction::LandNow);
        }
        Event::Emergency => {
            s.phase = Phase::Disarmed;
            flight = Some(FlightAction::Emergency);
        }
    }
    let actions = match flight {
        Some(_) => Actions {
            flight,
            guidance: Guidance::Manual,
        },
        None => actions(&s, inputs),
    };
    (s, actions)
}

/// The first phase of a mode when it is armed (or re-armed).
fn enter(mut s: AutopilotState, inputs: &AutopilotInputs<'_>) -> AutopilotState {
    s.phase = match s.mode {
        AutopilotMode::Standby if inputs.has_template => Seeking,
        AutopilotMode::Standby => Waiting,
        AutopilotMode::Sentry if inputs.flying => Seeking,
        AutopilotMode::Sentry => Watching,
        AutopilotMode::Search => return apply(s, Nearest, inputs),
    };
    s
}

fn tick(cfg: &AutopilotConfig, s: AutopilotState, inputs: &AutopilotInputs<'_>) -> AutopilotState {
    RULES
        .iter()
        .find(|r| {
            r.from == s.phase
                && r.mode.is_none_or(|m| m == s.mode)
                && holds(cfg, &s, r.when, inputs)
        })
        .map_or(s, |r| apply(s, r.then, inputs))
}

fn holds(
    cfg: &AutopilotConfig,
    s: &AutopilotState,
    when: When,
    inputs: &AutopilotInputs<'_>,
) -> bool {
    match when {
        When::Visible => inputs.target_visible,
        When::Hidden => !inputs.target_visible,
        When::Template => inputs.has_template,
        When::NoTemplate => !inputs.has_template,
        When::LossTimedOut => s
            .last_seen_ms
            .is_none_or(|t| inputs.now_ms.saturating_sub(t) >= cfg.loss_timeout_ms),
        When::Arrived => inputs
            .waypoints
            .get(s.waypoint)
            .is_some_and(|w| MapPoint::new(w.x, w.y).distance(inputs.position) <= w.r),
        When::OffRoute => s.waypoint >= inputs.waypoints.len(),
        When::HasRoute => !inputs.waypoints.is_empty(),
    }
}

fn apply(mut s: AutopilotState, then: Then, inputs: &AutopilotInputs<'_>) -> AutopilotState {
    match then {
        Go(phase) => s.phase = phase,
        Nearest => match nearest_waypoint(inputs.waypoints, inputs.position) {
            Some(i) => (s.phase, s.waypoint) = (Returning, i),
            None => (s.phase, s.waypoint) = (Seeking, 0),
        },
        Next => {
            s.waypoint = (s.waypoint + 1) % inputs.waypoints.len().max(1);
            s.phase = Patrolling;
        }
    }
    s
}

/// What the phase asks for this tick.
fn actions(s: &AutopilotState, inputs: &AutopilotInputs<'_>) -> Actions {
    if s.phase.airborne() && !inputs.flying {
        return Actions {
            flight: Some(FlightAction::Takeoff),
            guidance: Guidance::Hold,
        };
    }
    let guidance = match s.phase {
        Phase::Disarmed => Guidance::Manual,
        Waiting | Watching if inputs.flying => Guidance::Hold,
        Waiting | Watching => Guidance::Ground,
        Seeking | Lost => Guidance::Hold,
        Pursuing => Guidance::Pursue,
        Returning | Patrolling => match inputs.waypoints.get(s.waypoint) {
            Some(w) => Guidance::FlyTo {
                to: MapPoint::new(w.x, w.y),
                radius_m: w.r,
            },
            None => Guidance::Hold,
        },
    };
    Actions {
        flight: None,
        guidance,
    }
}
