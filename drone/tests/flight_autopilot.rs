//! A scripted search mission through the flight-logic APIs the pursuit loop wires together
//! (issue 9): commands → arbitration → autopilot events; each 30 ms tick → autopilot step →
//! guidance → navigation / pursuit → PCMD → a kinematic drone → dead reckoning. Asserts the
//! order of what happens (waypoints reached, the 4 s loss rule, nearest-waypoint resume,
//! manual override and re-arm), never timings of the machine.

use pursuit_drone::autopilot::{
    step, AutopilotConfig, AutopilotInputs, AutopilotState, Event, Guidance, Phase,
};
use pursuit_drone::command::{arbitrate, AutopilotMode, Command, FlightAction, Waypoint};
use pursuit_drone::control::{ControlConfig, FlightInputs, Motion, Pcmd};
use pursuit_drone::manual::Key;
use pursuit_drone::mapping::{DeadReckoning, MapConfig};
use pursuit_drone::text;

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

struct Mission {
    cfg: AutopilotConfig,
    control: ControlConfig,
    map: MapConfig,
    state: AutopilotState,
    dr: DeadReckoning,
    /// True kinematic state: x, y, heading, forward speed (m/s, first-order lag).
    truth: (f64, f64, f64, f64),
    flying: bool,
    now_ms: u64,
    /// Phases in order of appearance (deduplicated).
    phases: Vec<Phase>,
    /// Waypoint indices flown to, in order (deduplicated).
    flown_to: Vec<usize>,
}

impl Mission {
    fn new() -> Self {
        let cfg = AutopilotConfig::default();
        Self {
            cfg,
            control: ControlConfig::default(),
            map: MapConfig::default(),
            state: AutopilotState::new(&cfg),
            dr: DeadReckoning::new(),
            truth: (0.0, 0.0, 0.0, 0.0),
            flying: false,
            now_ms: 0,
            phases: vec![],
            flown_to: vec![],
        }
    }

    fn inputs(&self, visible: bool) -> AutopilotInputs<'static> {
        AutopilotInputs {
            now_ms: self.now_ms,
            flying: self.flying,
            has_template: true,
            target_visible: visible,
            position: self.dr.pose().point(),
            waypoints: &ROUTE,
        }
    }

    /// Commands of one tick, the way the loop applies them.
    fn commands(&mut self, cmds: Vec<Command>) {
        for cmd in arbitrate(cmds) {
            if let Some(event) = Event::from_command(&cmd) {
                let (s, _) = step(&self.cfg, &self.state, event, &self.inputs(false));
                self.state = s;
            }
        }
    }

    fn tick(&mut self, visible: bool) {
        self.now_ms += 30;
        let (s, actions) = step(&self.cfg, &self.state, Event::Tick, &self.inputs(visible));
        self.state = s;
        if actions.flight == Some(FlightAction::Takeoff) {
            self.flying = true; // the kinematic drone takes off at once
        }
        let pose = self.dr.pose();
        let motion = match actions.guidance {
            Guidance::FlyTo { to, radius_m } => {
                if self.flown_to.last() != Some(&self.state.waypoint) {
                    self.flown_to.push(self.state.waypoint);
                }
                pursuit_drone::control::navigate(
                    &self.control,
                    pose.point(),
                    pose.psi_deg,
                    to,
                    radius_m,
                )
                .motion
            }
            // Pursuit itself is tested in flight_pursuit.rs; here the target stands still.
            Guidance::Pursue | Guidance::Hold | Guidance::Ground | Guidance::Manual => Motion::ZERO,
        };
        self.fly(motion.to_pcmd(&self.control));
        if self.phases.last() != Some(&self.state.phase) {
            self.phases.push(self.state.phase);
        }
    }

    /// Kinematic drone: forward speed follows the PCMD with a 0.3 s lag, yaw rate directly.
    fn fly(&mut self, pcmd: Pcmd) {
        let dt = 0.03;
        let (x, y, psi, v) = &mut self.truth;
        let target_v = -f64::from(pcmd.pitch) * self.control.drone_max_speed_mps;
        *v += (target_v - *v) * (dt / 0.3);
        *psi += f64::from(pcmd.yaw) * self.control.drone_max_yaw_dps * dt;
        let (s, c) = psi.to_radians().sin_cos();
        *x += *v * c * dt;
        *y += *v * s * dt;
        let navdata = FlightInputs {
            t_ms: self.now_ms,
            alt_m: 1.2,
            vx_mps: *v,
            vy_mps: 0.0,
            psi_deg: (*psi + 180.0).rem_euclid(360.0) - 180.0,
            battery_pct: 80,
            navdata_age_ms: Some(10),
            flying: self.flying,
        };
        self.dr.step(&self.map, &navdata);
    }

    fn run(&mut self, seconds: f64, visible: bool) {
        for _ in 0..(seconds * 1000.0 / 30.0) as usize {
            self.tick(visible);
        }
    }
}

#[test]
fn search_patrol_loss_rule_and_resume() {
    let mut m = Mission::new();
    m.commands(text::parse("ACTD AUTO3").unwrap());
    assert_eq!(m.state.mode, AutopilotMode::Search);
    // 2.5 laps of the 16 m square at ≤ 0.75 m/s, turning at each corner.
    m.run(120.0, false);
    assert!(m.flying);
    let expected: Vec<usize> = (0..m.flown_to.len()).map(|i| i % 4).collect();
    assert_eq!(
        m.flown_to, expected,
        "closed route in order from the nearest waypoint"
    );
    assert!(m.flown_to.len() >= 6, "patrolled on: {:?}", m.flown_to);

    // The target appears: pursue. Then a 3 s occlusion: hover, keep looking, no return.
    m.run(2.0, true);
    assert_eq!(m.state.phase, Phase::Pursuing);
    m.run(3.0, false);
    assert_eq!(m.state.phase, Phase::Lost);
    m.run(1.0, true);
    assert_eq!(m.state.phase, Phase::Pursuing);

    // Lost for 5 s: at 4 s fly to the waypoint nearest to where the drone is, then patrol on.
    let at_loss = m.dr.pose().point();
    let nearest = pursuit_drone::autopilot::nearest_waypoint(&ROUTE, at_loss).unwrap();
    m.phases.clear();
    m.flown_to.clear();
    m.run(3.9, false);
    assert_eq!(m.phases, [Phase::Lost]);
    m.run(30.0, false);
    assert_eq!(
        m.phases[..3],
        [Phase::Lost, Phase::Returning, Phase::Patrolling]
    );
    assert_eq!(
        m.flown_to[..2],
        [nearest, (nearest + 1) % 4],
        "resume at the nearest waypoint"
    );
}

#[test]
fn manual_override_and_re_arm() {
    let mut m = Mission::new();
    m.commands(vec![Command::Autopilot {
        armed: true,
        mode: Some(AutopilotMode::Search),
    }]);
    m.run(10.0, false);
    assert_eq!(m.state.phase, Phase::Patrolling);
    // A key press disarms at once, whatever the autopilot was doing.
    m.commands(vec![Command::Key {
        key: Key::D,
        down: true,
    }]);
    assert!(!m.state.armed());
    m.run(2.0, true);
    assert_eq!(
        m.state.phase,
        Phase::Disarmed,
        "the autopilot never overrides manual input"
    );
    // F re-arms the same mode, resuming the patrol at the nearest waypoint.
    let nearest = pursuit_drone::autopilot::nearest_waypoint(&ROUTE, m.dr.pose().point()).unwrap();
    m.commands(vec![Command::Key {
        key: Key::F,
        down: true,
    }]);
    assert_eq!(
        (m.state.phase, m.state.waypoint),
        (Phase::Returning, nearest)
    );
    // Land now in the same tick as a re-arm: land now wins.
    m.commands(vec![
        Command::Autopilot {
            armed: true,
            mode: None,
        },
        Command::Key {
            key: Key::Esc,
            down: true,
        },
        Command::Goto { x: 1.0, y: 1.0 },
    ]);
    assert!(!m.state.armed());
}
