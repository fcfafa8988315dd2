//! Every transition of the §4.4 state machine, one table row each.

use super::*;
use crate::command::{AutopilotMode as M, Recording, Waypoint};
use crate::manual::Key;
use Guidance as G;
use Phase as P;

const ROUTE: [Waypoint; 4] = [
    Waypoint {
        x: 2.0,
        y: 2.0,
        r: 0.3,
    },
    Waypoint {
        x: 2.0,
        y: -2.0,
        r: 0.3,
    },
    Waypoint {
        x: -2.0,
        y: -2.0,
        r: 0.3,
    },
    Waypoint {
        x: -2.0,
        y: 2.0,
        r: 0.3,
    },
];

/// The world of one row; defaults: t = 10 s, flying, template, target hidden, at the origin,
/// the square route.
#[derive(Clone, Copy)]
struct World {
    now_ms: u64,
    flying: bool,
    template: bool,
    visible: bool,
    at: (f64, f64),
    route: &'static [Waypoint],
}

const W: World = World {
    now_ms: 10_000,
    flying: true,
    template: true,
    visible: false,
    at: (0.0, 0.0),
    route: &ROUTE,
};

impl World {
    fn landed(self) -> Self {
        Self {
            flying: false,
            ..self
        }
    }
    fn seen(self) -> Self {
        Self {
            visible: true,
            ..self
        }
    }
    fn no_template(self) -> Self {
        Self {
            template: false,
            ..self
        }
    }
    fn at(self, x: f64, y: f64) -> Self {
        Self { at: (x, y), ..self }
    }
    fn time(self, now_ms: u64) -> Self {
        Self { now_ms, ..self }
    }
    fn route(self, route: &'static [Waypoint]) -> Self {
        Self { route, ..self }
    }
    fn inputs(&self) -> AutopilotInputs<'static> {
        AutopilotInputs {
            now_ms: self.now_ms,
            flying: self.flying,
            has_template: self.template,
            target_visible: self.visible,
            position: MapPoint::new(self.at.0, self.at.1),
            waypoints: self.route,
        }
    }
}

fn st(mode: M, phase: Phase, waypoint: usize) -> AutopilotState {
    // Last seen at 6 s: 4 s before the default time.
    AutopilotState {
        mode,
        phase,
        waypoint,
        last_seen_ms: Some(6_000),
    }
}

fn fly_to(i: usize) -> Guidance {
    G::FlyTo {
        to: MapPoint::new(ROUTE[i].x, ROUTE[i].y),
        radius_m: ROUTE[i].r,
    }
}

const TAKEOFF: Option<FlightAction> = Some(FlightAction::Takeoff);

/// (name, mode, phase, waypoint, event, world, expected mode, phase, waypoint, flight, guidance)
type Row = (
    &'static str,
    M,
    Phase,
    usize,
    Event,
    World,
    M,
    Phase,
    usize,
    Option<FlightAction>,
    Guidance,
);

#[rustfmt::skip]
fn table() -> Vec<Row> {
    use Event::*;
    let land_now = Some(FlightAction::LandNow);
    let emergency = Some(FlightAction::Emergency);
    vec![
        ("disarmed: autopilot steers nothing",  M::Standby, P::Disarmed, 0, Tick, W.seen(), M::Standby, P::Disarmed, 0, None, G::Manual),
        // Standby.
        ("standby armed without template waits", M::Standby, P::Disarmed, 0, Arm(None), W.landed().no_template(), M::Standby, P::Waiting, 0, None, G::Ground),
        ("standby waiting in the air hovers",    M::Standby, P::Waiting, 0, Tick, W.no_template(), M::Standby, P::Waiting, 0, None, G::Hold),
        ("standby armed with template takes off", M::Standby, P::Disarmed, 0, Arm(None), W.landed(), M::Standby, P::Seeking, 0, TAKEOFF, G::Hold),
        ("template arrives: take off",           M::Standby, P::Waiting, 0, Tick, W.landed(), M::Standby, P::Seeking, 0, TAKEOFF, G::Hold),
        ("template removed: wait",               M::Standby, P::Seeking, 0, Tick, W.no_template(), M::Standby, P::Waiting, 0, None, G::Hold),
        ("seeking, nothing seen: hover",         M::Standby, P::Seeking, 0, Tick, W, M::Standby, P::Seeking, 0, None, G::Hold),
        ("standby acquires: pursue",             M::Standby, P::Seeking, 0, Tick, W.seen(), M::Standby, P::Pursuing, 0, None, G::Pursue),
        ("pursuing, still seen",                 M::Standby, P::Pursuing, 0, Tick, W.seen(), M::Standby, P::Pursuing, 0, None, G::Pursue),
        ("standby loses target: hover and look", M::Standby, P::Pursuing, 0, Tick, W, M::Standby, P::Seeking, 0, None, G::Hold),
        // Sentry.
        ("sentry armed landed watches",          M::Sentry, P::Disarmed, 0, Arm(None), W.landed(), M::Sentry, P::Watching, 0, None, G::Ground),
        ("sentry armed in the air seeks",        M::Sentry, P::Disarmed, 0, Arm(None), W, M::Sentry, P::Seeking, 0, None, G::Hold),
        ("sentry watching, nobody: stay landed", M::Sentry, P::Watching, 0, Tick, W.landed(), M::Sentry, P::Watching, 0, None, G::Ground),
        ("sentry acquires: take off, pursue",    M::Sentry, P::Watching, 0, Tick, W.landed().seen(), M::Sentry, P::Pursuing, 0, TAKEOFF, G::Hold),
        ("sentry pursuing once airborne",        M::Sentry, P::Pursuing, 0, Tick, W.seen(), M::Sentry, P::Pursuing, 0, None, G::Pursue),
        ("sentry loses target: hover and look",  M::Sentry, P::Pursuing, 0, Tick, W, M::Sentry, P::Seeking, 0, None, G::Hold),
        ("sentry reacquires",                    M::Sentry, P::Seeking, 0, Tick, W.seen(), M::Sentry, P::Pursuing, 0, None, G::Pursue),
        // Search.
        ("search armed: nearest waypoint",       M::Search, P::Disarmed, 0, Arm(None), W.landed().at(-1.5, -3.0), M::Search, P::Returning, 2, TAKEOFF, G::Hold),
        ("search flies to it once airborne",     M::Search, P::Returning, 2, Tick, W.at(-1.5, -3.0), M::Search, P::Returning, 2, None, fly_to(2)),
        ("search without route hovers",          M::Search, P::Disarmed, 0, Arm(None), W.route(&[]), M::Search, P::Seeking, 0, None, G::Hold),
        ("search seeking gets a route",          M::Search, P::Seeking, 0, Tick, W.at(2.0, -1.0), M::Search, P::Returning, 1, None, fly_to(1)),
        ("returning arrives: patrol the next",   M::Search, P::Returning, 2, Tick, W.at(-2.1, -2.1), M::Search, P::Patrolling, 3, None, fly_to(3)),
        ("patrolling en route",                  M::Search, P::Patrolling, 3, Tick, W.at(-2.0, 0.0), M::Search, P::Patrolling, 3, None, fly_to(3)),
        ("patrol is a closed route",             M::Search, P::Patrolling, 3, Tick, W.at(-2.0, 1.8), M::Search, P::Patrolling, 0, None, fly_to(0)),
        ("patrol acquires: pursue",              M::Search, P::Patrolling, 1, Tick, W.seen(), M::Search, P::Pursuing, 1, None, G::Pursue),
        ("returning acquires: pursue",           M::Search, P::Returning, 1, Tick, W.seen(), M::Search, P::Pursuing, 1, None, G::Pursue),
        ("search loses target: hover first",     M::Search, P::Pursuing, 1, Tick, W.time(6_100), M::Search, P::Lost, 1, None, G::Hold),
        ("lost 3.999 s: keep looking",           M::Search, P::Lost, 1, Tick, W.time(9_999), M::Search, P::Lost, 1, None, G::Hold),
        ("lost 4 s: nearest waypoint",           M::Search, P::Lost, 1, Tick, W.at(-1.0, 3.0), M::Search, P::Returning, 3, None, fly_to(3)),
        ("lost 4 s without route: hover",        M::Search, P::Lost, 1, Tick, W.route(&[]), M::Search, P::Seeking, 0, None, G::Hold),
        ("lost, seen again: pursue",             M::Search, P::Lost, 1, Tick, W.seen(), M::Search, P::Pursuing, 1, None, G::Pursue),
        ("route emptied while patrolling",       M::Search, P::Patrolling, 3, Tick, W.route(&[]), M::Search, P::Seeking, 0, None, G::Hold),
        ("route shortened: nearest",             M::Search, P::Patrolling, 3, Tick, W.route(&ROUTE[..2]).at(1.0, -2.0), M::Search, P::Returning, 1, None, fly_to(1)),
        ("route replaced while patrolling",      M::Search, P::Patrolling, 0, RouteChanged, W.at(-2.0, -1.0), M::Search, P::Returning, 2, None, fly_to(2)),
        ("route replaced while pursuing",        M::Search, P::Pursuing, 0, RouteChanged, W.seen(), M::Search, P::Pursuing, 0, None, G::Pursue),
        // Manual override, re-arm, mode selection.
        ("manual override while pursuing",       M::Standby, P::Pursuing, 0, ManualOverride, W.seen(), M::Standby, P::Disarmed, 0, None, G::Manual),
        ("manual override while watching",       M::Sentry, P::Watching, 0, ManualOverride, W.landed(), M::Sentry, P::Disarmed, 0, None, G::Manual),
        ("manual override while patrolling",     M::Search, P::Patrolling, 2, ManualOverride, W, M::Search, P::Disarmed, 2, None, G::Manual),
        ("manual override while lost",           M::Search, P::Lost, 2, ManualOverride, W, M::Search, P::Disarmed, 2, None, G::Manual),
        ("re-arm resumes at the nearest waypoint", M::Search, P::Disarmed, 2, Arm(None), W.at(1.9, 2.5), M::Search, P::Returning, 0, None, fly_to(0)),
        ("re-arm standby in the air",            M::Standby, P::Disarmed, 0, Arm(None), W, M::Standby, P::Seeking, 0, None, G::Hold),
        ("arm in a chosen mode",                 M::Standby, P::Disarmed, 0, Arm(Some(M::Sentry)), W.landed(), M::Sentry, P::Watching, 0, None, G::Ground),
        ("switch mode while armed",              M::Sentry, P::Watching, 0, Arm(Some(M::Search)), W.landed(), M::Search, P::Returning, 0, TAKEOFF, G::Hold),
        ("disarm",                               M::Search, P::Patrolling, 1, Disarm, W, M::Search, P::Disarmed, 1, None, G::Manual),
        ("cycle while disarmed: select only",    M::Standby, P::Disarmed, 0, CycleMode, W, M::Sentry, P::Disarmed, 0, None, G::Manual),
        ("cycle while armed: enter next mode",   M::Standby, P::Seeking, 0, CycleMode, W.landed(), M::Sentry, P::Watching, 0, None, G::Ground),
        ("cycle search → standby",               M::Search, P::Patrolling, 1, CycleMode, W, M::Standby, P::Seeking, 1, None, G::Hold),
        // Land now and emergency win from every phase.
        ("land now while pursuing",              M::Standby, P::Pursuing, 0, LandNow, W.seen(), M::Standby, P::Disarmed, 0, land_now, G::Manual),
        ("land now while disarmed",              M::Standby, P::Disarmed, 0, LandNow, W, M::Standby, P::Disarmed, 0, land_now, G::Manual),
        ("land now while patrolling",            M::Search, P::Patrolling, 1, LandNow, W, M::Search, P::Disarmed, 1, land_now, G::Manual),
        ("emergency while patrolling",           M::Search, P::Patrolling, 1, Emergency, W, M::Search, P::Disarmed, 1, emergency, G::Manual),
        ("emergency while watching",             M::Sentry, P::Watching, 0, Emergency, W.landed(), M::Sentry, P::Disarmed, 0, emergency, G::Manual),
    ]
}

#[test]
fn every_transition() {
    let cfg = AutopilotConfig::default();
    for (name, mode, phase, wp, event, world, e_mode, e_phase, e_wp, e_flight, e_guidance) in
        table()
    {
        let (next, actions) = step(&cfg, &st(mode, phase, wp), event, &world.inputs());
        assert_eq!(
            (next.mode, next.phase, next.waypoint),
            (e_mode, e_phase, e_wp),
            "{name}"
        );
        assert_eq!(
            actions,
            Actions {
                flight: e_flight,
                guidance: e_guidance
            },
            "{name}"
        );
        assert_eq!(next.armed(), e_phase != P::Disarmed, "{name}");
    }
}

#[test]
fn every_phase_is_covered_by_the_table() {
    use std::collections::HashSet;
    let from: HashSet<Phase> = table().iter().map(|r| r.2).collect();
    let to: HashSet<Phase> = table().iter().map(|r| r.7).collect();
    for p in [
        P::Disarmed,
        P::Waiting,
        P::Watching,
        P::Seeking,
        P::Pursuing,
        P::Lost,
        P::Returning,
        P::Patrolling,
    ] {
        assert!(from.contains(&p) && to.contains(&p), "{p:?}");
    }
}

#[test]
fn seeing_the_target_refreshes_the_loss_clock() {
    let cfg = AutopilotConfig::default();
    let (s, _) = step(
        &cfg,
        &st(M::Search, P::Pursuing, 0),
        Event::Tick,
        &W.seen().time(20_000).inputs(),
    );
    assert_eq!(s.last_seen_ms, Some(20_000));
    let (s, _) = step(&cfg, &s, Event::Tick, &W.time(23_999).inputs());
    assert_eq!(s.phase, P::Lost);
    let (s, _) = step(&cfg, &s, Event::Tick, &W.time(23_999).inputs());
    assert_eq!(s.phase, P::Lost, "3.999 s after the last detection");
    let (s, _) = step(&cfg, &s, Event::Tick, &W.time(24_000).inputs());
    assert_eq!(s.phase, P::Returning);
}

#[test]
fn commands_map_to_events() {
    let key = |key, down| Command::Key { key, down };
    let cases = [
        (key(Key::W, true), Some(Event::ManualOverride)),
        (key(Key::W, false), None),
        (key(Key::Space, true), Some(Event::ManualOverride)),
        (key(Key::F, true), Some(Event::Arm(None))),
        (key(Key::G, true), Some(Event::CycleMode)),
        (key(Key::Esc, true), Some(Event::LandNow)),
        (key(Key::V, true), None),
        (
            Command::flight(FlightAction::Emergency),
            Some(Event::Emergency),
        ),
        (
            Command::flight(FlightAction::Takeoff),
            Some(Event::ManualOverride),
        ),
        (
            Command::Goto { x: 1.0, y: 1.0 },
            Some(Event::ManualOverride),
        ),
        (
            Command::Move { dx: 1.0, dy: 1.0 },
            Some(Event::ManualOverride),
        ),
        (
            Command::Autopilot {
                armed: true,
                mode: Some(M::Search),
            },
            Some(Event::Arm(Some(M::Search))),
        ),
        (
            Command::Autopilot {
                armed: false,
                mode: None,
            },
            Some(Event::Disarm),
        ),
        (
            Command::Waypoints {
                waypoints: ROUTE.to_vec(),
            },
            Some(Event::RouteChanged),
        ),
        (
            Command::Record {
                what: Recording::Video,
                on: None,
            },
            None,
        ),
        (Command::Camera { camera: None }, None),
        (Command::SelectCandidate { candidate: 3 }, None),
    ];
    for (cmd, event) in cases {
        assert_eq!(Event::from_command(&cmd), event, "{cmd:?}");
        // The arbitration helper and the state machine agree on what disarms.
        let disarms = matches!(
            event,
            Some(Event::ManualOverride | Event::Disarm | Event::LandNow | Event::Emergency)
        );
        assert_eq!(cmd.disarms_autopilot(), disarms, "{cmd:?}");
    }
}

#[test]
fn phase_properties() {
    assert!(!P::Watching.airborne() && P::Watching.acquiring());
    assert!(P::Patrolling.airborne() && P::Patrolling.acquiring());
    assert!(P::Pursuing.airborne() && !P::Pursuing.acquiring());
    assert!(!P::Disarmed.airborne() && !P::Disarmed.acquiring());
    let s = AutopilotState::new(&AutopilotConfig {
        initial_mode: M::Search,
        ..Default::default()
    });
    assert!(!s.armed() && s.mode == M::Search);
}
