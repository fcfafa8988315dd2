//! Dead reckoning (drone.md §4.3) on scripted flights: the true path is integrated finely
//! (1 ms), navdata is sampled from it at the demo rate (≈ 15 Hz, jittered timestamps) and fed
//! to `DeadReckoning`; the estimate must stay within 5 % of the distance flown.

use pursuit_drone::control::FlightInputs;
use pursuit_drone::mapping::{DeadReckoning, MapConfig, MapPoint};

/// One leg of a scripted flight: accelerate, cruise, brake along a body direction, or turn.
#[derive(Clone, Copy)]
enum Leg {
    /// Move `metres` along body direction `dir_deg` (0 forward, 90 right) with a trapezoidal
    /// speed profile (0.5 m/s², 1 m/s top speed).
    Move { metres: f64, dir_deg: f64 },
    /// Turn in place by `deg` (clockwise positive) at 60 °/s.
    Turn { deg: f64 },
}

/// The true state at 1 ms resolution: (t_ms, x, y, vx_body, vy_body, psi).
fn fly(legs: &[Leg]) -> Vec<(u64, f64, f64, f64, f64, f64)> {
    let (mut x, mut y, mut psi, mut t) = (0.0f64, 0.0f64, 0.0f64, 0u64);
    let mut out = vec![(0, 0.0, 0.0, 0.0, 0.0, 0.0)];
    let dt = 0.001;
    for leg in legs {
        match *leg {
            Leg::Move { metres, dir_deg } => {
                let (acc, top) = (0.5, 1.0);
                let mut done = 0.0;
                let mut v = 0.0f64;
                while done < metres {
                    let braking = v * v / (2.0 * acc) >= metres - done;
                    v = if braking {
                        (v - acc * dt).max(0.02)
                    } else {
                        (v + acc * dt).min(top)
                    };
                    let step = (v * dt).min(metres - done);
                    done += step;
                    let (s, c) = (psi + dir_deg).to_radians().sin_cos();
                    x += step * c;
                    y += step * s;
                    t += 1;
                    let (bs, bc) = dir_deg.to_radians().sin_cos();
                    out.push((t, x, y, v * bc, v * bs, psi));
                }
            }
            Leg::Turn { deg } => {
                let steps = (deg.abs() / 60.0 * 1000.0).round() as u64;
                for _ in 0..steps {
                    psi += deg / steps as f64;
                    t += 1;
                    out.push((t, x, y, 0.0, 0.0, psi));
                }
            }
        }
        for _ in 0..300 {
            t += 1;
            out.push((t, x, y, 0.0, 0.0, psi));
        }
    }
    out
}

/// Feeds the navdata samples (every 66–67 ms, as a 15 Hz stream) to dead reckoning; returns the
/// estimated and true final positions and the distance flown.
fn reckon(legs: &[Leg]) -> (MapPoint, MapPoint, f64) {
    let truth = fly(legs);
    let cfg = MapConfig::default();
    let mut dr = DeadReckoning::new();
    let mut next_sample = 0u64;
    let mut k = 0u64;
    for &(t, _, _, vx, vy, psi) in &truth {
        if t >= next_sample {
            let wrapped = (psi + 180.0).rem_euclid(360.0) - 180.0; // navdata ψ is ±180°
            let s = FlightInputs {
                t_ms: t,
                alt_m: 1.0,
                vx_mps: vx,
                vy_mps: vy,
                psi_deg: wrapped,
                ..Default::default()
            };
            dr.step(&cfg, &s);
            k += 1;
            next_sample = t + if k.is_multiple_of(3) { 67 } else { 66 };
        }
    }
    let flown: f64 = truth
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).hypot(w[1].2 - w[0].2))
        .sum();
    let &(_, x, y, ..) = truth.last().unwrap();
    (dr.pose().point(), MapPoint::new(x, y), flown)
}

#[test]
fn straight_3_m_flight_within_5_percent() {
    let (est, truth, flown) = reckon(&[Leg::Move {
        metres: 3.0,
        dir_deg: 0.0,
    }]);
    assert!((flown - 3.0).abs() < 1e-6);
    assert!((truth.x - 3.0).abs() < 1e-6);
    let err = est.distance(truth);
    assert!(
        err <= 0.05 * flown,
        "error {err:.3} m over {flown:.2} m (estimate {est:?})"
    );
    assert!(est.y.abs() < 0.01, "{est:?}");
}

#[test]
fn straight_flight_after_a_turn_goes_the_right_way() {
    // Turn to heading 135° (south-east), then 3 m forward: ends at (−2.12, 2.12).
    let (est, truth, flown) = reckon(&[
        Leg::Turn { deg: 135.0 },
        Leg::Move {
            metres: 3.0,
            dir_deg: 0.0,
        },
    ]);
    assert!((truth.x + 2.1213).abs() < 1e-3 && (truth.y - 2.1213).abs() < 1e-3);
    assert!(est.distance(truth) <= 0.05 * flown, "{est:?} vs {truth:?}");
}

#[test]
fn square_flight_with_turns_within_5_percent() {
    // 2 m forward, 90° clockwise, four times: a square back to the start, turning through
    // the ±180° wrap of navdata ψ.
    let mut legs = Vec::new();
    for _ in 0..4 {
        legs.push(Leg::Move {
            metres: 2.0,
            dir_deg: 0.0,
        });
        legs.push(Leg::Turn { deg: 90.0 });
    }
    let (est, truth, flown) = reckon(&legs);
    assert!((flown - 8.0).abs() < 1e-6);
    assert!(truth.distance(MapPoint::ORIGIN) < 1e-6);
    assert!(
        est.distance(truth) <= 0.05 * flown,
        "closing error {est:?} over {flown} m"
    );
    // Each corner too: check the partial flights.
    let corners = [(2.0, 0.0), (2.0, 2.0), (0.0, 2.0)];
    for (n, &(cx, cy)) in corners.iter().enumerate() {
        let (est, truth, flown) = reckon(&legs[..2 * (n + 1)]);
        assert!(
            truth.distance(MapPoint::new(cx, cy)) < 1e-6,
            "corner {n}: {truth:?}"
        );
        assert!(
            est.distance(truth) <= 0.05 * flown,
            "corner {n}: {est:?} vs {truth:?}"
        );
    }
}

#[test]
fn square_flight_sideways_without_turning() {
    // Forward, right, back, left with the nose kept north: body vx/vy each take their turn.
    let legs: Vec<Leg> = [0.0, 90.0, 180.0, 270.0]
        .iter()
        .map(|&dir_deg| Leg::Move {
            metres: 2.0,
            dir_deg,
        })
        .collect();
    let (est, truth, flown) = reckon(&legs);
    assert!(truth.distance(MapPoint::ORIGIN) < 1e-6);
    assert!(est.distance(truth) <= 0.05 * flown, "{est:?}");
    let (est, truth, _) = reckon(&legs[..2]);
    assert!(
        truth.distance(MapPoint::new(2.0, 2.0)) < 1e-6,
        "right of north is east"
    );
    assert!(est.distance(truth) <= 0.05 * 4.0, "{est:?}");
}
