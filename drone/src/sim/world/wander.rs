//! Walking paths for people placed at run time: a person appears standing in
//! view of the drone's start pose, then wanders with turns and pauses, passes behind one of
//! the scenario's occluders when there is one nearby, and loops — always inside the map.
//!
//! Why these numbers: GHD finds rendered people reliably within ≈ 2.5–4 m at 640x360
//! (the standby scenario's measurement), so the walk starts 3.5 m ahead and stands there
//! long enough for an acquisition; walking speeds stay at 0.45–0.6 m/s, under the
//! autopilot's 0.75 m/s surge cap (drone.md §4.1), so a pursuit can keep up.

use super::scenario::{OccluderSpec, Scenario, Waypoint};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Where and how a wander starts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WanderStart {
    /// Distance ahead of the drone start (m).
    pub ahead_m: f64,
    /// Offset to the right of the drone's view axis (m; negative = left).
    pub right_m: f64,
    /// How long the person stands at the start (s).
    pub stand_s: f64,
}

impl Default for WanderStart {
    fn default() -> Self {
        WanderStart {
            ahead_m: 3.5,
            right_m: 0.0,
            stand_s: 4.0,
        }
    }
}

/// Legs of one loop (besides the start and the occluder pass).
const LEGS: usize = 7;
/// Leg length range (m).
const LEG_M: (f64, f64) = (3.0, 6.0);
/// Turn range at each waypoint (degrees, either side).
const TURN_DEG: (f64, f64) = (35.0, 110.0);
/// Walking speed range (m/s).
const SPEED: (f64, f64) = (0.45, 0.6);
/// Pause range at a pausing waypoint (s).
const PAUSE_S: (f64, f64) = (1.5, 3.0);
/// Distance kept from the world's edge (m): the geofence margin the missions use.
const EDGE_M: f64 = 3.0;
/// Clearance kept from an occluder's footprint (m).
const CLEAR_M: f64 = 0.6;
/// Occluders farther than this from the start are not passed (m).
const OCCLUDER_REACH_M: f64 = 14.0;
/// Headings tried per leg before giving up on a leg.
const TRIES: usize = 24;

/// The waypoints of a wander for `scenario` (looped by the caller's `loop_path`): the first
/// waypoint is in view of the drone start and holds the stand; every waypoint is inside the
/// map by `EDGE_M` and outside every occluder.
pub fn wander_path(scenario: &Scenario, start: WanderStart, seed: u64) -> Vec<Waypoint> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x3A4D_E20F_7A11);
    let d = &scenario.drone;
    let (s, c) = d.yaw_deg.to_radians().sin_cos();
    let p0 = (
        d.x + c * start.ahead_m - s * start.right_m,
        d.y + s * start.ahead_m + c * start.right_m,
    );
    let p0 = clamp_in(scenario, p0);
    let mut first = Waypoint::at(p0.0, p0.1);
    first.pause_s = start.stand_s;
    let mut path = vec![first];
    // The first leg walks across the view (a turn of ±90° from the drone's heading).
    let side = if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
    let mut heading = d.yaw_deg + side * 90.0;
    let pass_at = nearby_occluder(scenario, p0).map(|o| (rng.gen_range(2..LEGS - 1), o));
    for leg in 0..LEGS {
        if let Some((at, o)) = pass_at {
            if at == leg {
                let from = last(&path);
                let pass = pass_behind(scenario, o, from, &mut rng);
                if let Some(end) = pass.last() {
                    let before = pass
                        .len()
                        .checked_sub(2)
                        .map_or(from, |i| (pass[i].x, pass[i].y));
                    heading = bearing(before, (end.x, end.y));
                }
                path.extend(pass);
                continue;
            }
        }
        if let Some((w, h)) = next_leg(scenario, last(&path), heading, &mut rng) {
            path.push(w);
            heading = h;
        }
    }
    path
}

fn last(path: &[Waypoint]) -> (f64, f64) {
    let w = path[path.len() - 1];
    (w.x, w.y)
}

fn bearing(a: (f64, f64), b: (f64, f64)) -> f64 {
    (b.1 - a.1).atan2(b.0 - a.0).to_degrees()
}

/// One leg from `from`, turning from `heading`; `None` when no heading gives a clear leg.
fn next_leg(
    s: &Scenario,
    from: (f64, f64),
    heading: f64,
    rng: &mut ChaCha8Rng,
) -> Option<(Waypoint, f64)> {
    for _ in 0..TRIES {
        let turn =
            rng.gen_range(TURN_DEG.0..TURN_DEG.1) * if rng.gen_bool(0.5) { 1.0 } else { -1.0 };
        let h = heading + turn;
        let len = rng.gen_range(LEG_M.0..LEG_M.1);
        let (sn, cs) = h.to_radians().sin_cos();
        let to = (from.0 + cs * len, from.1 + sn * len);
        if inside(s, to) && leg_clear(s, from, to) {
            let mut w = Waypoint::at(to.0, to.1);
            w.speed_mps = Some(rng.gen_range(SPEED.0..SPEED.1));
            if rng.gen_bool(0.35) {
                w.pause_s = rng.gen_range(PAUSE_S.0..PAUSE_S.1);
            }
            return Some((w, h));
        }
    }
    None
}

/// Two waypoints that take the person round the far side of `o` (as seen from `from`).
fn pass_behind(
    s: &Scenario,
    o: &OccluderSpec,
    from: (f64, f64),
    rng: &mut ChaCha8Rng,
) -> Vec<Waypoint> {
    let (dx, dy) = (o.x - from.0, o.y - from.1);
    let n = (dx * dx + dy * dy).sqrt().max(1e-6);
    let (ux, uy) = (dx / n, dy / n);
    let (rx, ry) = (-uy, ux);
    let behind = half_extent(o) + CLEAR_M + 0.4;
    let across = half_extent(o) + CLEAR_M + 1.0;
    let pts = [
        (
            o.x + ux * behind - rx * across,
            o.y + uy * behind - ry * across,
        ),
        (
            o.x + ux * behind + rx * across,
            o.y + uy * behind + ry * across,
        ),
    ];
    pts.iter()
        .filter(|&&p| inside(s, p) && !in_any_occluder(s, p))
        .map(|&(x, y)| {
            let mut w = Waypoint::at(x, y);
            w.speed_mps = Some(rng.gen_range(SPEED.0..SPEED.1));
            w
        })
        .collect()
}

/// The nearest occluder within reach of `p`.
fn nearby_occluder(s: &Scenario, p: (f64, f64)) -> Option<&OccluderSpec> {
    s.occluders
        .iter()
        .map(|o| (o, ((o.x - p.0).powi(2) + (o.y - p.1).powi(2)).sqrt()))
        .filter(|(_, d)| *d <= OCCLUDER_REACH_M)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(o, _)| o)
}

/// Radius of the circle round an occluder's footprint (m).
fn half_extent(o: &OccluderSpec) -> f64 {
    (o.size_m[0].powi(2) + o.size_m[1].powi(2)).sqrt() / 2.0
}

fn in_any_occluder(s: &Scenario, p: (f64, f64)) -> bool {
    s.occluders
        .iter()
        .any(|o| ((o.x - p.0).powi(2) + (o.y - p.1).powi(2)).sqrt() < half_extent(o) + CLEAR_M)
}

/// The segment a → b keeps its clearance from every occluder.
fn leg_clear(s: &Scenario, a: (f64, f64), b: (f64, f64)) -> bool {
    s.occluders.iter().all(|o| {
        let (vx, vy) = (b.0 - a.0, b.1 - a.1);
        let len2 = (vx * vx + vy * vy).max(1e-12);
        let t = (((o.x - a.0) * vx + (o.y - a.1) * vy) / len2).clamp(0.0, 1.0);
        let (px, py) = (a.0 + vx * t, a.1 + vy * t);
        ((o.x - px).powi(2) + (o.y - py).powi(2)).sqrt() >= half_extent(o) + CLEAR_M
    })
}

/// Inside the map by `EDGE_M` (half the margin on worlds too small for it).
pub fn inside(s: &Scenario, p: (f64, f64)) -> bool {
    let [n, e] = s.world.size_m;
    let (mx, my) = (margin(n), margin(e));
    p.0.abs() <= n / 2.0 - mx && p.1.abs() <= e / 2.0 - my
}

fn margin(side: f64) -> f64 {
    EDGE_M.min(side / 4.0)
}

fn clamp_in(s: &Scenario, p: (f64, f64)) -> (f64, f64) {
    let [n, e] = s.world.size_m;
    let (hx, hy) = (n / 2.0 - margin(n), e / 2.0 - margin(e));
    (p.0.clamp(-hx, hx), p.1.clamp(-hy, hy))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::world::scenario::OccluderKind;

    fn view_contains(s: &Scenario, p: (f64, f64)) -> bool {
        // Inside the front camera's horizontal field of view (f = 560 px at 640 px wide).
        let half_fov = (320.0_f64 / s.camera.focal_px).atan().to_degrees();
        let d = &s.drone;
        let b = bearing((d.x, d.y), p);
        let off = (b - d.yaw_deg + 540.0).rem_euclid(360.0) - 180.0;
        off.abs() < half_fov
    }

    #[test]
    fn starts_in_view_and_stays_in_the_map() {
        for seed in 0..40 {
            let mut s = Scenario::default_scene();
            s.drone.yaw_deg = (seed as f64) * 37.0;
            s.drone.x = if seed % 3 == 0 { 14.0 } else { 0.0 };
            let path = wander_path(&s, WanderStart::default(), seed);
            assert!(path.len() >= 5, "seed {seed}: {} waypoints", path.len());
            let p0 = (path[0].x, path[0].y);
            assert!(
                view_contains(&s, p0),
                "seed {seed}: start {p0:?} not in view"
            );
            assert!(path[0].pause_s > 0.0);
            for w in &path {
                assert!(inside(&s, (w.x, w.y)), "seed {seed}: {w:?} outside");
                assert!(
                    !in_any_occluder(&s, (w.x, w.y)),
                    "seed {seed}: {w:?} in an occluder"
                );
            }
            // The default scene has its target: the wanderer joins as a distractor.
            let mut p = crate::sim::world::scenario::PersonSpec::walking(
                "w",
                crate::sim::world::scenario::Role::Distractor,
                path,
            );
            p.loop_path = true;
            s.people.push(p);
            s.validate().unwrap();
        }
    }

    #[test]
    fn turns_pauses_and_a_pass_behind_the_pillar() {
        let s = Scenario::default_scene();
        let pillar = s.occluders[0].clone();
        assert_eq!(pillar.kind, OccluderKind::Pillar);
        let (mut paused, mut behind) = (0, false);
        for seed in 0..10 {
            let path = wander_path(&s, WanderStart::default(), seed);
            paused += path[1..].iter().filter(|w| w.pause_s > 0.0).count();
            // Behind = farther from the start than the pillar, within 3 m of it.
            let d0 = |x: f64, y: f64| (x.powi(2) + y.powi(2)).sqrt();
            behind |= path.iter().any(|w| {
                d0(w.x, w.y) > d0(pillar.x, pillar.y)
                    && ((w.x - pillar.x).powi(2) + (w.y - pillar.y).powi(2)).sqrt() < 3.0
            });
            let headings: Vec<f64> = path
                .windows(2)
                .map(|w| bearing((w[0].x, w[0].y), (w[1].x, w[1].y)))
                .collect();
            assert!(
                headings.windows(2).any(|h| (h[1] - h[0]).abs() > 20.0),
                "no turn"
            );
        }
        assert!(paused > 0, "no pause in 10 paths");
        assert!(behind, "no pass behind the pillar in 10 paths");
    }

    #[test]
    fn the_same_seed_gives_the_same_path() {
        let s = Scenario::default_scene();
        assert_eq!(
            wander_path(&s, WanderStart::default(), 5),
            wander_path(&s, WanderStart::default(), 5)
        );
        assert_ne!(
            wander_path(&s, WanderStart::default(), 5),
            wander_path(&s, WanderStart::default(), 6)
        );
    }
}
