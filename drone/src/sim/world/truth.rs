//! Ground truth per rendered frame (issue 4 item 5, evaluation.md `pursuit sim --record`
//! and `--truth-port`): every person's visible box from the rendered id buffer, full box,
//! upper-body box by the body model of drone.md §4.0, visible fraction, and 3D poses.
//! Boxes are 0-based `[x, y, w, h]` in output pixels; the visible box has inclusive
//! integer extent (w = x_max − x_min + 1).

use super::pose::CameraPose;
use super::scenario::Role;
use opencv::core::Mat;
use opencv::prelude::*;
use serde::{Deserialize, Serialize};

/// The truth of one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameTruth {
    /// Simulated time (s).
    pub t_s: f64,
    /// Frame width (px).
    pub width: i32,
    /// Frame height (px).
    pub height: i32,
    /// Camera pose.
    pub drone: CameraPose,
    /// Every person of the scenario, in scenario order.
    pub people: Vec<PersonTruth>,
}

/// One person's truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PersonTruth {
    /// Index in the scenario.
    pub index: usize,
    /// Name.
    pub name: String,
    /// Target or distractor.
    pub role: Role,
    /// In the world at this time.
    pub present: bool,
    /// Feet position (north, east, up; m).
    pub position_m: [f64; 3],
    /// Walking heading (degrees clockwise from north).
    pub heading_deg: f64,
    /// Walking speed (m/s).
    pub speed_mps: f64,
    /// Height (m).
    pub height_m: f64,
    /// Horizontal distance from the camera (m).
    pub distance_m: f64,
    /// Depth of the upper-body centre along the optical axis (m) — the D of drone.md §4.1.
    pub depth_m: Option<f64>,
    /// Rendered pixels of this person.
    pub visible_px: u32,
    /// Visible pixels / pixels of the whole unoccluded silhouette (0 when hidden or out of view).
    pub visible_fraction: f64,
    /// Bounding box of the rendered pixels.
    pub visible_box: Option<[f64; 4]>,
    /// Box of the whole silhouette (may extend beyond the frame); `None` when behind the camera.
    pub full_box: Option<[f64; 4]>,
    /// Upper-body box (body model band × the silhouette's width there).
    pub upper_box: Option<[f64; 4]>,
}

impl FrameTruth {
    /// The target's truth, if the scenario has one.
    pub fn target(&self) -> Option<&PersonTruth> {
        self.people.iter().find(|p| p.role == Role::Target)
    }
}

/// Pixel count and bounds of one id in the id buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct IdStats {
    /// Pixels.
    pub count: u32,
    /// Leftmost column.
    pub x0: i32,
    /// Topmost row.
    pub y0: i32,
    /// Rightmost column.
    pub x1: i32,
    /// Bottom row.
    pub y1: i32,
}

impl IdStats {
    fn empty() -> IdStats {
        IdStats {
            count: 0,
            x0: i32::MAX,
            y0: i32::MAX,
            x1: -1,
            y1: -1,
        }
    }

    /// Inclusive-extent box, when any pixel is set.
    pub fn rect(&self) -> Option<[f64; 4]> {
        (self.count > 0).then(|| {
            [
                f64::from(self.x0),
                f64::from(self.y0),
                f64::from(self.x1 - self.x0 + 1),
                f64::from(self.y1 - self.y0 + 1),
            ]
        })
    }
}

/// One pass over the id buffer: stats of ids 1..=n (index 0 = id 1).
pub fn id_stats(ids: &Mat, n: usize) -> opencv::Result<Vec<IdStats>> {
    let mut out = vec![IdStats::empty(); n];
    let w = ids.cols() as usize;
    let data = ids.data_bytes()?;
    for (row, line) in data.chunks_exact(w).enumerate() {
        for (col, &id) in line.iter().enumerate() {
            if id == 0 || usize::from(id) > n {
                continue;
            }
            let s = &mut out[usize::from(id) - 1];
            let (c, r) = (col as i32, row as i32);
            s.count += 1;
            s.x0 = s.x0.min(c);
            s.x1 = s.x1.max(c);
            s.y0 = s.y0.min(r);
            s.y1 = s.y1.max(r);
        }
    }
    Ok(out)
}

/// Bounding box of points (px) as `[x, y, w, h]`.
pub fn bounds(pts: &[(f64, f64)]) -> Option<[f64; 4]> {
    let first = pts.first()?;
    let (mut x0, mut y0, mut x1, mut y1) = (first.0, first.1, first.0, first.1);
    for &(u, v) in pts {
        x0 = x0.min(u);
        y0 = y0.min(v);
        x1 = x1.max(u);
        y1 = y1.max(v);
    }
    Some([x0, y0, x1 - x0, y1 - y0])
}

/// Area of a polygon (shoelace).
pub fn polygon_area(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (a, b) = (pts[i], pts[(i + 1) % n]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        .abs()
        / 2.0
}
