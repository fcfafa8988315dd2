//! Where each person is at time t: a timeline of walking legs and pauses along the
//! scripted waypoints (issue 4 item 1: path, speed, pauses, turns).

use super::scenario::{AfterEnd, PersonSpec};

/// A person's kinematic state at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkState {
    /// North (m).
    pub x: f64,
    /// East (m).
    pub y: f64,
    /// Heading of travel, clockwise from north (degrees).
    pub heading_deg: f64,
    /// Current speed (m/s; 0 while pausing).
    pub speed_mps: f64,
    /// Distance walked since entering (m), for the gait phase.
    pub walked_m: f64,
}

/// One leg: walk from `from` to `to` during [t0, t1), then pause until `t2`.
#[derive(Debug, Clone, Copy)]
struct Leg {
    from: (f64, f64),
    to: (f64, f64),
    t0: f64,
    t1: f64,
    t2: f64,
    d0: f64,
}

/// The precomputed timeline of one person.
#[derive(Debug, Clone)]
pub struct Walk {
    start_s: f64,
    looping: bool,
    vanish: bool,
    legs: Vec<Leg>,
    first_pause: f64,
    cycle_s: f64,
    cycle_m: f64,
    origin: (f64, f64),
}

impl Walk {
    /// Build the timeline of `p` (validated: non-empty path, positive speeds).
    pub fn new(p: &PersonSpec) -> Walk {
        let pts: Vec<(f64, f64)> = p.path.iter().map(|w| (w.x, w.y)).collect();
        let mut order: Vec<usize> = (1..pts.len()).collect();
        if p.loop_path && pts.len() > 1 {
            order.push(0);
        }
        let (mut t, mut d) = (p.path[0].pause_s, 0.0);
        let mut prev = pts[0];
        let mut legs = Vec::with_capacity(order.len());
        for i in order {
            let w = &p.path[i];
            let len = ((w.x - prev.0).powi(2) + (w.y - prev.1).powi(2)).sqrt();
            let v = w.speed_mps.unwrap_or(p.speed_mps);
            let t1 = t + len / v;
            legs.push(Leg {
                from: prev,
                to: pts[i],
                t0: t,
                t1,
                t2: t1 + w.pause_s,
                d0: d,
            });
            t = t1 + w.pause_s;
            d += len;
            prev = pts[i];
        }
        Walk {
            start_s: p.start_s,
            looping: p.loop_path && legs.len() > 1,
            vanish: p.after_end == AfterEnd::Vanish,
            first_pause: p.path[0].pause_s,
            cycle_s: t,
            cycle_m: d,
            legs,
            origin: pts[0],
        }
    }

    /// State at time `t`, `None` when the person is not in the world.
    pub fn at(&self, t: f64) -> Option<WalkState> {
        let mut tau = t - self.start_s;
        if tau < 0.0 {
            return None;
        }
        let mut base_m = 0.0;
        if self.looping && self.cycle_s > 0.0 {
            // The first waypoint's pause happens once, before the first cycle.
            if tau >= self.first_pause {
                let period = self.cycle_s - self.first_pause;
                let n = ((tau - self.first_pause) / period).floor();
                tau -= n * period;
                base_m = n * self.cycle_m;
            }
        } else if tau >= self.cycle_s && self.vanish && !self.legs.is_empty() {
            return None;
        }
        let heading = |a: (f64, f64), b: (f64, f64)| {
            (b.1 - a.1).atan2(b.0 - a.0).to_degrees().rem_euclid(360.0)
        };
        let Some(first) = self.legs.first() else {
            return Some(WalkState {
                x: self.origin.0,
                y: self.origin.1,
                heading_deg: 0.0,
                speed_mps: 0.0,
                walked_m: 0.0,
            });
        };
        if tau < first.t0 {
            let h = heading(first.from, first.to);
            return Some(WalkState {
                x: self.origin.0,
                y: self.origin.1,
                heading_deg: h,
                speed_mps: 0.0,
                walked_m: base_m,
            });
        }
        let leg = self
            .legs
            .iter()
            .find(|l| tau < l.t2)
            .unwrap_or(&self.legs[self.legs.len() - 1]);
        let h = heading(leg.from, leg.to);
        let len = ((leg.to.0 - leg.from.0).powi(2) + (leg.to.1 - leg.from.1).powi(2)).sqrt();
        if tau < leg.t1 {
            let s = (tau - leg.t0) / (leg.t1 - leg.t0);
            return Some(WalkState {
                x: leg.from.0 + (leg.to.0 - leg.from.0) * s,
                y: leg.from.1 + (leg.to.1 - leg.from.1) * s,
                heading_deg: h,
                speed_mps: len / (leg.t1 - leg.t0),
                walked_m: base_m + leg.d0 + len * s,
            });
        }
        Some(WalkState {
            x: leg.to.0,
            y: leg.to.1,
            heading_deg: h,
            speed_mps: 0.0,
            walked_m: base_m + leg.d0 + len,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::world::scenario::{Role, Waypoint};

    fn person(path: Vec<Waypoint>, looping: bool) -> PersonSpec {
        let mut p = PersonSpec::walking("p", Role::Target, path);
        p.speed_mps = 1.0;
        p.loop_path = looping;
        p
    }

    #[test]
    fn walks_pauses_and_loops() {
        let mut b = Waypoint::at(0.0, 4.0);
        b.pause_s = 2.0;
        let w = Walk::new(&person(vec![Waypoint::at(0.0, 0.0), b], true));
        let s = w.at(2.0).unwrap();
        assert!(
            (s.y - 2.0).abs() < 1e-9 && (s.heading_deg - 90.0).abs() < 1e-9 && s.speed_mps == 1.0
        );
        let s = w.at(5.0).unwrap();
        assert!((s.y - 4.0).abs() < 1e-9 && s.speed_mps == 0.0);
        let s = w.at(7.0).unwrap();
        assert!((s.y - 3.0).abs() < 1e-9 && (s.heading_deg - 270.0).abs() < 1e-9);
        // One cycle is 4 + 2 + 4 = 10 s.
        let s = w.at(12.0).unwrap();
        assert!((s.y - 2.0).abs() < 1e-9 && (s.walked_m - 10.0).abs() < 1e-9);
    }

    #[test]
    fn start_time_and_vanish() {
        let mut p = person(vec![Waypoint::at(0.0, 0.0), Waypoint::at(3.0, 0.0)], false);
        p.start_s = 20.0;
        p.after_end = AfterEnd::Vanish;
        let w = Walk::new(&p);
        assert!(w.at(19.9).is_none());
        assert!((w.at(21.0).unwrap().x - 1.0).abs() < 1e-9);
        assert!(w.at(23.5).is_none());
        p.after_end = AfterEnd::Stay;
        assert_eq!(Walk::new(&p).at(100.0).unwrap().x, 3.0);
    }

    #[test]
    fn single_waypoint_stands_still() {
        let w = Walk::new(&person(vec![Waypoint::at(5.0, 1.0)], true));
        let s = w.at(30.0).unwrap();
        assert_eq!((s.x, s.y, s.speed_mps), (5.0, 1.0, 0.0));
    }
}
