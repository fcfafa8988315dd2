//! Bounded trajectory storage, decimated for display (drone.md §4.3, gcs.md §1.1).

use serde::{Deserialize, Serialize};

use super::{MapConfig, MapPoint, Pose};

/// One stored point of the path, numbered so that clients can ask for what is new.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackPoint {
    /// Strictly increasing number of the point (kept when older points are thinned).
    pub seq: u64,
    /// Time, ms (loop clock).
    pub t_ms: u64,
    /// North, m.
    pub x: f64,
    /// East, m.
    pub y: f64,
    /// Altitude, m.
    pub z: f64,
}

impl TrackPoint {
    /// The horizontal position.
    pub fn point(&self) -> MapPoint {
        MapPoint {
            x: self.x,
            y: self.y,
        }
    }
}

/// The flown path: a point every `min_spacing_m`, at most `trajectory_capacity` points.
///
/// When full, every other stored point except the newest is dropped: memory stays bounded for
/// a mission of any length while the whole path stays drawable (older parts at coarser
/// resolution) — what the map needs, unlike a ring buffer that would forget the start.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    points: Vec<TrackPoint>,
    next_seq: u64,
    capacity: usize,
    min_spacing_m: f64,
}

impl Trajectory {
    /// An empty trajectory with the limits of `cfg` (capacity at least 2).
    pub fn new(cfg: &MapConfig) -> Self {
        Self {
            points: Vec::new(),
            next_seq: 0,
            capacity: cfg.trajectory_capacity.max(2),
            min_spacing_m: cfg.min_spacing_m,
        }
    }

    /// Records the pose at `t_ms` if it moved at least the spacing from the last stored point.
    /// Returns whether a point was stored.
    pub fn record(&mut self, t_ms: u64, pose: &Pose) -> bool {
        let moved = self
            .points
            .last()
            .is_none_or(|last| last.point().distance(pose.point()) >= self.min_spacing_m);
        if !moved {
            return false;
        }
        self.points.push(TrackPoint {
            seq: self.next_seq,
            t_ms,
            x: pose.x,
            y: pose.y,
            z: pose.z,
        });
        self.next_seq += 1;
        if self.points.len() > self.capacity {
            self.thin();
        }
        true
    }

    /// Keeps every other point (the first, the third, ...) and always the newest.
    fn thin(&mut self) {
        let Some(newest) = self.points.pop() else {
            return;
        };
        let mut index = 0;
        self.points.retain(|_| {
            index += 1;
            index % 2 == 1
        });
        self.points.push(newest);
    }

    /// Every stored point, oldest first.
    pub fn points(&self) -> &[TrackPoint] {
        &self.points
    }

    /// Stored points numbered after `seq` (telemetry deltas: send `last().seq` next time).
    pub fn since(&self, seq: Option<u64>) -> &[TrackPoint] {
        let start = seq.map_or(0, |s| self.points.partition_point(|p| p.seq <= s));
        &self.points[start..]
    }

    /// At most `max_points` positions spread evenly over the stored path, always including the
    /// first and the newest, for drawing.
    pub fn decimated(&self, max_points: usize) -> Vec<MapPoint> {
        let n = self.points.len();
        if n <= max_points.max(2) {
            return self.points.iter().map(TrackPoint::point).collect();
        }
        let m = max_points.max(2);
        (0..m)
            .map(|i| self.points[i * (n - 1) / (m - 1)].point())
            .collect()
    }

    /// Forgets the path (numbering continues, so clients' delta cursors stay valid).
    pub fn clear(&mut self) {
        self.points.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(x: f64) -> Pose {
        Pose {
            x,
            y: 0.0,
            z: 1.0,
            psi_deg: 0.0,
        }
    }

    fn cfg(capacity: usize) -> MapConfig {
        MapConfig {
            trajectory_capacity: capacity,
            min_spacing_m: 0.1,
            ..MapConfig::default()
        }
    }

    #[test]
    fn hovering_does_not_fill_the_store() {
        let mut t = Trajectory::new(&cfg(100));
        assert!(t.record(0, &pose(0.0)));
        assert!(!t.record(1, &pose(0.05)));
        assert!(t.record(2, &pose(0.1)));
        assert_eq!(t.points().len(), 2);
    }

    #[test]
    fn bounded_and_keeps_the_whole_path() {
        let mut t = Trajectory::new(&cfg(10));
        for i in 0..1000 {
            t.record(i, &pose(i as f64));
        }
        assert!(t.points().len() <= 10, "{}", t.points().len());
        assert_eq!(t.points().first().unwrap().x, 0.0, "start kept");
        assert_eq!(t.points().last().unwrap().x, 999.0, "newest kept");
        assert!(t.points().windows(2).all(|w| w[0].seq < w[1].seq));
    }

    #[test]
    fn deltas_since_a_cursor() {
        let mut t = Trajectory::new(&cfg(100));
        for i in 0..5 {
            t.record(i, &pose(i as f64));
        }
        assert_eq!(t.since(None).len(), 5);
        let cursor = t.since(None).last().map(|p| p.seq);
        assert!(t.since(cursor).is_empty());
        t.record(5, &pose(5.0));
        assert_eq!(t.since(cursor).len(), 1);
        assert_eq!(
            t.since(Some(1)).iter().map(|p| p.x).collect::<Vec<_>>(),
            [2.0, 3.0, 4.0, 5.0]
        );
        t.clear();
        t.record(6, &pose(6.0));
        assert_eq!(t.since(cursor)[0].seq, 6);
    }

    #[test]
    fn decimation_spreads_and_keeps_the_ends() {
        let mut t = Trajectory::new(&cfg(1000));
        for i in 0..101 {
            t.record(i, &pose(i as f64));
        }
        let d = t.decimated(11);
        assert_eq!(
            d.iter().map(|p| p.x).collect::<Vec<_>>(),
            (0..11).map(|i| (i * 10) as f64).collect::<Vec<_>>()
        );
        assert_eq!(t.decimated(500).len(), 101);
    }
}
