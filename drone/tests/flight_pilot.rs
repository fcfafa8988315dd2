//! The assembled flight logic (`autopilot::Pilot`) as the pursuit loop drives it: arbitration,
//! manual override, dead-man, map clicks, pursuit, and the §4.7 failsafes at the composition
//! level (navdata stall → hover, battery 15 % → home and land, 10 % → land, geofence → hover).

use pursuit_drone::autopilot::{Effect, FlightConfig, Order, Perception, Phase, Pilot, PilotError};
use pursuit_drone::command::{AutopilotMode, Command, FlightAction, Recording, Waypoint};
use pursuit_drone::control::{FlightInputs, Pcmd, TargetObservation};
use pursuit_drone::failsafe::Alert;
use pursuit_drone::manual::Key;
use pursuit_drone::mapping::MapPoint;

fn nav(t_ms: u64) -> FlightInputs {
    FlightInputs {
        t_ms,
        alt_m: 1.2,
        psi_deg: 0.0,
        battery_pct: 80,
        navdata_age_ms: Some(20),
        flying: true,
        ..Default::default()
    }
}

fn key(key: Key, down: bool) -> Command {
    Command::Key { key, down }
}

fn none() -> Perception {
    Perception {
        has_template: true,
        target: None,
    }
}

/// A target centred, far away (D > C): pursuit surges forward.
fn far_target() -> Perception {
    let t = TargetObservation {
        cx: 320.0,
        cy: 180.0,
        h_px: 40.0,
        frame_w: 640.0,
        frame_h: 360.0,
    };
    Perception {
        has_template: true,
        target: Some(t),
    }
}

fn moving(order: Order) -> Pcmd {
    match order {
        Order::Move(p) => p,
        other => panic!("expected a move, got {other:?}"),
    }
}

/// Flies north at 1 m/s in navdata for `ms`, returning the last tick's time.
fn drift_north(p: &mut Pilot, from_ms: u64, ms: u64) -> u64 {
    let mut t = from_ms;
    while t < from_ms + ms {
        t += 30;
        p.tick(
            &FlightInputs {
                vx_mps: 1.0,
                ..nav(t)
            },
            &none(),
        );
    }
    t
}

#[test]
fn key_disarms_the_autopilot_and_the_dead_man_releases_it() {
    let mut p = Pilot::new(FlightConfig::default());
    p.commands(
        vec![Command::Autopilot {
            armed: true,
            mode: Some(AutopilotMode::Standby),
        }],
        0,
    );
    assert_eq!(
        p.tick(&nav(30), &far_target()).order,
        Order::Hover,
        "template seen: seeking"
    );
    let out = p.tick(&nav(60), &far_target());
    assert_eq!(p.autopilot().phase, Phase::Pursuing);
    assert!(moving(out.order).pitch < 0.0, "pursuing forward");
    assert!(out.target.is_some_and(|t| t.distance_m > 5.0));

    p.commands(vec![key(Key::A, true)], 70);
    assert!(!p.autopilot().armed(), "manual override");
    let out = p.tick(&nav(90), &far_target());
    assert_eq!(
        moving(out.order),
        Pcmd {
            roll: -1.0,
            ..Pcmd::ZERO
        },
        "manual key, not pursuit"
    );
    // Held by repeats, then silence: 500 ms after the last refresh the key is released.
    p.commands(vec![key(Key::A, true)], 300);
    assert!(matches!(p.tick(&nav(799), &none()).order, Order::Move(_)));
    assert_eq!(p.tick(&nav(800), &none()).order, Order::Hover);
    // F re-arms.
    p.commands(vec![key(Key::F, true)], 900);
    assert_eq!(p.autopilot().phase, Phase::Seeking);
}

#[test]
fn land_now_wins_over_everything_in_the_same_tick() {
    let mut p = Pilot::new(FlightConfig::default());
    p.commands(
        vec![Command::Autopilot {
            armed: true,
            mode: None,
        }],
        0,
    );
    let results = p.commands(
        vec![
            key(Key::W, true),
            Command::flight(FlightAction::LandNow),
            Command::Goto { x: 3.0, y: 0.0 },
            key(Key::F, true),
        ],
        10,
    );
    assert_eq!(results.len(), 1, "only the land-now survives arbitration");
    assert!(!p.autopilot().armed());
    assert_eq!(p.tick(&nav(30), &far_target()).order, Order::Land);
    assert_eq!(p.goal(), None);
    // Emergency beats land now.
    p.commands(
        vec![
            key(Key::Esc, true),
            Command::flight(FlightAction::Emergency),
        ],
        40,
    );
    assert_eq!(p.tick(&nav(60), &none()).order, Order::Emergency);
    assert_eq!(
        p.tick(&nav(90), &none()).order,
        Order::Hover,
        "emergency is sent once (a toggle)"
    );
}

#[test]
fn map_click_flies_there_and_stops_within_the_radius() {
    let mut p = Pilot::new(FlightConfig::default());
    p.commands(vec![Command::Goto { x: 0.0, y: 2.0 }], 0);
    let out = p.tick(&nav(30), &none());
    assert!(
        moving(out.order).yaw > 0.0,
        "east of a north heading: clockwise"
    );
    assert_eq!(out.intended, Some(MapPoint::new(0.0, 2.0)));
    let path = p.trajectory().decimated(100);
    let scene = p.map_scene(&path, 640.0);
    assert_eq!(
        scene.intended,
        Some(MapPoint::new(0.0, 2.0)),
        "the map shows the goal"
    );
    assert!((scene.fov_deg - 59.49).abs() < 0.01);
    // MOV is relative to the current (dead-reckoned) position.
    let t = drift_north(&mut p, 30, 990);
    let x = p.pose().x;
    p.commands(vec![Command::Move { dx: 0.2, dy: 0.0 }], t);
    assert_eq!(p.goal(), Some(MapPoint::new(x + 0.2, 0.0)));
    assert_eq!(
        p.tick(&nav(t + 30), &none()).order,
        Order::Hover,
        "within 0.3 m: arrived"
    );
    assert_eq!(p.goal(), None);
    assert_eq!(
        p.command(
            &Command::Goto {
                x: f64::NAN,
                y: 0.0
            },
            t
        ),
        Err(PilotError::NotFinite)
    );
}

#[test]
fn navdata_stall_makes_the_next_order_a_hover() {
    let mut p = Pilot::new(FlightConfig::default());
    p.commands(vec![key(Key::W, true)], 0);
    assert!(matches!(p.tick(&nav(30), &none()).order, Order::Move(_)));
    p.commands(vec![key(Key::W, true)], 40);
    let stale = FlightInputs {
        navdata_age_ms: Some(250),
        ..nav(60)
    };
    let out = p.tick(&stale, &none());
    assert_eq!(out.order, Order::Hover);
    assert_eq!(out.alerts, [Alert::NavdataStale { age_ms: 250 }]);
}

#[test]
fn battery_15_returns_home_and_lands_10_lands_now() {
    let mut p = Pilot::new(FlightConfig::default());
    let t = drift_north(&mut p, 0, 3000);
    assert!(p.pose().x > 2.5);
    p.commands(
        vec![Command::Autopilot {
            armed: true,
            mode: Some(AutopilotMode::Standby),
        }],
        t,
    );
    let low = FlightInputs {
        battery_pct: 15,
        ..nav(t + 30)
    };
    let out = p.tick(&low, &far_target());
    assert_eq!(out.alerts, [Alert::BatteryLow { pct: 15 }]);
    let pcmd = moving(out.order);
    assert!(
        pcmd.yaw.abs() > 0.4 && pcmd.pitch.abs() < 1e-6,
        "turning round to fly home first"
    );
    assert!(!p.autopilot().armed(), "the failsafe ends the mission");
    // Back home (dead reckoning says so): land.
    let mut t = t + 30;
    while p.pose().x > 0.25 {
        t += 30;
        p.tick(
            &FlightInputs {
                vx_mps: -1.0,
                battery_pct: 15,
                ..nav(t)
            },
            &none(),
        );
    }
    assert_eq!(
        p.tick(
            &FlightInputs {
                battery_pct: 15,
                ..nav(t + 30)
            },
            &none()
        )
        .order,
        Order::Land
    );
    // 10 %: land now, wherever.
    let mut q = Pilot::new(FlightConfig::default());
    drift_north(&mut q, 0, 3000);
    let out = q.tick(
        &FlightInputs {
            battery_pct: 10,
            ..nav(3100)
        },
        &none(),
    );
    assert_eq!(
        (out.order, out.alerts),
        (Order::Land, vec![Alert::BatteryCritical { pct: 10 }])
    );
    // And no take-off on a low battery.
    let landed = FlightInputs {
        flying: false,
        battery_pct: 14,
        ..nav(4000)
    };
    q.commands(vec![Command::flight(FlightAction::Takeoff)], 4000);
    assert_eq!(q.tick(&landed, &none()).order, Order::Hover);
}

#[test]
fn geofence_holds_at_the_fence() {
    let mut p = Pilot::new(FlightConfig::default());
    let t = drift_north(&mut p, 0, 4500); // ≈ 4.5 m north, the fence is at 5 m
    assert!(p.pose().x > 4.2 && p.pose().x < 5.0, "{:?}", p.pose());
    p.commands(vec![key(Key::W, true)], t);
    let out = p.tick(&nav(t + 30), &none());
    assert_eq!(
        (out.order, out.alerts),
        (Order::Hover, vec![Alert::Geofence])
    );
    // Backing off is allowed.
    p.commands(vec![key(Key::W, false), key(Key::S, true)], t + 40);
    assert!(moving(p.tick(&nav(t + 60), &none()).order).pitch > 0.0);
}

#[test]
fn routes_effects_and_errors() {
    let mut p = Pilot::new(FlightConfig::default());
    let route = vec![
        Waypoint {
            x: 1.0,
            y: 1.0,
            r: 0.3,
        },
        Waypoint {
            x: -1.0,
            y: 1.0,
            r: 0.3,
        },
    ];
    assert_eq!(
        p.command(
            &Command::Waypoints {
                waypoints: route.clone()
            },
            0
        ),
        Ok(None)
    );
    assert_eq!(p.route(), &route[..]);
    let bad = vec![Waypoint {
        x: 1.0,
        y: 1.0,
        r: -1.0,
    }];
    assert!(matches!(
        p.command(&Command::Waypoints { waypoints: bad }, 0),
        Err(PilotError::Route(_))
    ));
    assert_eq!(p.route(), &route[..], "a refused route changes nothing");
    assert_eq!(
        p.command(&key(Key::V, true), 0),
        Ok(Some(Effect::Record {
            what: Recording::Video,
            on: None
        }))
    );
    assert_eq!(
        p.command(&key(Key::V, true), 10),
        Ok(None),
        "a repeat fires nothing"
    );
    assert_eq!(
        p.command(&key(Key::X, true), 0),
        Ok(Some(Effect::Camera(None)))
    );
    // Search mode over the route: fly to the nearest waypoint.
    p.commands(
        vec![Command::Autopilot {
            armed: true,
            mode: Some(AutopilotMode::Search),
        }],
        20,
    );
    let pcmd = moving(p.tick(&nav(30), &none()).order);
    assert!(pcmd.yaw > 0.0, "waypoint (1, 1) is clockwise of north");
}

fn stick(roll: f32, pitch: f32, gaz: f32, yaw: f32) -> Command {
    Command::Stick {
        roll,
        pitch,
        gaz,
        yaw,
    }
}

#[test]
fn stick_flies_disarms_and_hovers_when_its_messages_stop() {
    let mut p = Pilot::new(FlightConfig::default());
    p.commands(
        vec![Command::Autopilot {
            armed: true,
            mode: Some(AutopilotMode::Standby),
        }],
        0,
    );
    p.commands(vec![stick(0.0, 0.0, 0.0, 0.0)], 10);
    assert!(p.autopilot().armed(), "a stick at rest is not an input");
    p.commands(vec![stick(0.25, -3.0, 0.0, 0.5)], 20);
    assert!(!p.autopilot().armed(), "a moved stick is a manual override");
    let pcmd = moving(p.tick(&nav(40), &none()).order);
    assert_eq!(
        (pcmd.roll, pcmd.pitch, pcmd.yaw),
        (0.25, -1.0, 0.5),
        "clamped"
    );
    // Added to a held key, then clamped.
    p.commands(vec![key(Key::W, true)], 50);
    assert_eq!(moving(p.tick(&nav(60), &none()).order).pitch, -1.0);
    p.commands(vec![key(Key::W, false)], 70);
    // No refresh for 300 ms: hover by itself.
    assert!(matches!(p.tick(&nav(319), &none()).order, Order::Move(_)));
    assert_eq!(p.tick(&nav(320), &none()).order, Order::Hover);
    // A release stops at once; a NaN is refused and changes nothing.
    p.commands(vec![stick(0.0, -0.5, 0.0, 0.0)], 400);
    assert_eq!(
        p.command(&stick(f32::NAN, 0.0, 0.0, 0.0), 410),
        Err(PilotError::StickNotFinite)
    );
    assert_eq!(moving(p.tick(&nav(420), &none()).order).pitch, -0.5);
    p.commands(vec![stick(0.0, 0.0, 0.0, 0.0)], 430);
    assert_eq!(p.tick(&nav(440), &none()).order, Order::Hover);
}
