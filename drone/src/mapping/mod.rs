//! Mapping (drone.md §4.0, §4.3): dead reckoning in the map frame, the bounded trajectory, the
//! target's map position and the map drawing.
//!
//! Map frame: origin = take-off point = map centre; X = north (map up), Y = east; headings are
//! clockwise from north, like navdata ψ (§4.0).

mod dead_reckoning;
mod draw;
#[cfg(feature = "runtime")]
mod raster;
mod target;
mod trajectory;

pub use dead_reckoning::{DeadReckoning, Pose};
pub use draw::{map_primitives, Colour, MapScene, MapView, Primitive};
#[cfg(feature = "runtime")]
pub use raster::{render_png, MapError, MAX_SIDE_PX, MIN_SIDE_PX};
pub use target::{horizontal_fov_deg, target_position};
pub use trajectory::{TrackPoint, Trajectory};

use serde::{Deserialize, Serialize};

/// A point of the map frame, m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct MapPoint {
    /// North, m.
    pub x: f64,
    /// East, m.
    pub y: f64,
}

impl MapPoint {
    /// The map centre (take-off point).
    pub const ORIGIN: Self = Self { x: 0.0, y: 0.0 };

    /// A point.
    pub fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// Euclidean distance, m.
    pub fn distance(self, other: Self) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }
}

/// Mapping settings (drone.md §4.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct MapConfig {
    /// Side of the square map, m (§4.3: 10 m × 10 m). Also the default geofence square.
    pub size_m: f64,
    /// Default map image side, px (§4.3: 250; `GET /api/map.png?size=` overrides).
    pub image_px: u32,
    /// Trajectory points kept; beyond it the stored path is thinned by half (bounded memory
    /// for missions of any length). 4096 points cover ≈ 200 m at the default spacing.
    pub trajectory_capacity: usize,
    /// A new trajectory point is stored only after moving this far, m (a hovering drone does
    /// not fill the store with one spot).
    pub min_spacing_m: f64,
    /// Longest navdata gap integrated by dead reckoning, ms: a stall (link lost, §4.7) must not
    /// turn the last velocity into a jump across the map.
    pub max_step_ms: u64,
    /// Length of the drawn field-of-view lines, m.
    pub fov_line_m: f64,
}

impl Default for MapConfig {
    fn default() -> Self {
        Self {
            size_m: 10.0,
            image_px: 250,
            trajectory_capacity: 4096,
            min_spacing_m: 0.05,
            max_step_ms: 500,
            fov_line_m: 2.0,
        }
    }
}
