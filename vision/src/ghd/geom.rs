//! Plain geometry and image planes shared by the GHD stages: axis-aligned
//! boxes in pixels (f64, so proportions like φ² stay exact) and `f32` planes
//! (row-major), which keep the per-pixel loops free of OpenCV call overhead.

use serde::{Deserialize, Serialize};

/// The golden ratio φ (docs/architecture.md: φ = 1.6180339887).
pub const PHI: f64 = 1.618_033_988_7;

/// An axis-aligned box: top-left corner `(x, y)`, size `w × h`, in pixels of
/// the image it refers to (origin top-left, x right, y down; docs/architecture.md).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Region {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width (≥ 0).
    pub w: f64,
    /// Height (≥ 0).
    pub h: f64,
}

impl Region {
    /// A box from its top-left corner and size (negative sizes become 0).
    pub fn new(x: f64, y: f64, w: f64, h: f64) -> Self {
        Self {
            x,
            y,
            w: w.max(0.0),
            h: h.max(0.0),
        }
    }

    /// A box from its centre and size (the block table of vision.md §2.3 gives centres).
    pub fn centred(cx: f64, cy: f64, w: f64, h: f64) -> Self {
        Self::new(cx - w.max(0.0) / 2.0, cy - h.max(0.0) / 2.0, w, h)
    }

    /// Centre x.
    pub fn cx(&self) -> f64 {
        self.x + self.w / 2.0
    }

    /// Centre y.
    pub fn cy(&self) -> f64 {
        self.y + self.h / 2.0
    }

    /// Right edge (exclusive).
    pub fn right(&self) -> f64 {
        self.x + self.w
    }

    /// Bottom edge (exclusive).
    pub fn bottom(&self) -> f64 {
        self.y + self.h
    }

    /// Area in square pixels.
    pub fn area(&self) -> f64 {
        self.w * self.h
    }

    /// The smallest box holding both.
    pub fn union(&self, o: &Region) -> Region {
        let x = self.x.min(o.x);
        let y = self.y.min(o.y);
        Region::new(
            x,
            y,
            self.right().max(o.right()) - x,
            self.bottom().max(o.bottom()) - y,
        )
    }

    /// The overlap of both (zero-sized when they do not touch).
    pub fn intersect(&self, o: &Region) -> Region {
        let x = self.x.max(o.x);
        let y = self.y.max(o.y);
        Region::new(
            x,
            y,
            self.right().min(o.right()) - x,
            self.bottom().min(o.bottom()) - y,
        )
    }

    /// Intersection over union (0 when both are empty).
    pub fn iou(&self, o: &Region) -> f64 {
        let i = self.intersect(o).area();
        let u = self.area() + o.area() - i;
        if u > 0.0 {
            i / u
        } else {
            0.0
        }
    }

    /// The box with every coordinate multiplied by `s` (working size → original size).
    pub fn scaled(&self, s: f64) -> Region {
        Region::new(self.x * s, self.y * s, self.w * s, self.h * s)
    }

    /// The box clipped to `[0, w) × [0, h)`.
    pub fn clipped(&self, w: f64, h: f64) -> Region {
        self.intersect(&Region::new(0.0, 0.0, w, h))
    }

    /// Integer pixel bounds `(x0, y0, x1, y1)` (exclusive ends) clipped to a `w × h` image.
    pub fn pixel_bounds(&self, w: usize, h: usize) -> (usize, usize, usize, usize) {
        let c = |v: f64, max: usize| (v.max(0.0) as usize).min(max);
        let x0 = c(self.x.floor(), w);
        let y0 = c(self.y.floor(), h);
        let x1 = c(self.right().ceil(), w).max(x0);
        let y1 = c(self.bottom().ceil(), h).max(y0);
        (x0, y0, x1, y1)
    }
}

/// A row-major `f32` image plane (`w × h`, `data.len() == w * h`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Plane {
    /// Width in pixels.
    pub w: usize,
    /// Height in pixels.
    pub h: usize,
    /// Row-major values.
    pub data: Vec<f32>,
}

impl Plane {
    /// A plane of `w × h` copies of `v`.
    pub fn filled(w: usize, h: usize, v: f32) -> Self {
        Self {
            w,
            h,
            data: vec![v; w * h],
        }
    }

    /// The value at column `x`, row `y` (caller keeps them in range).
    #[inline]
    pub fn at(&self, x: usize, y: usize) -> f32 {
        self.data[y * self.w + x]
    }

    /// Largest value (0 for an empty plane).
    pub fn max(&self) -> f32 {
        self.data.iter().copied().fold(0.0, f32::max)
    }
}

/// A row-major binary (or small-label) mask, `w × h`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mask {
    /// Width in pixels.
    pub w: usize,
    /// Height in pixels.
    pub h: usize,
    /// Row-major values (0 = off).
    pub data: Vec<u8>,
}

impl Mask {
    /// An all-zero mask.
    pub fn new(w: usize, h: usize) -> Self {
        Self {
            w,
            h,
            data: vec![0; w * h],
        }
    }

    /// Set every pixel of `r` (clipped) to `v`.
    pub fn fill_region(&mut self, r: &Region, v: u8) {
        let (x0, y0, x1, y1) = r.pixel_bounds(self.w, self.h);
        for y in y0..y1 {
            self.data[y * self.w + x0..y * self.w + x1].fill(v);
        }
    }

    /// Bounding box of the pixels equal to `v` (None when there are none).
    pub fn bbox_of(&self, v: u8) -> Option<Region> {
        let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
        for y in 0..self.h {
            for x in 0..self.w {
                if self.data[y * self.w + x] == v {
                    x0 = x0.min(x);
                    y0 = y0.min(y);
                    x1 = x1.max(x + 1);
                    y1 = y1.max(y + 1);
                }
            }
        }
        (x0 != usize::MAX)
            .then(|| Region::new(x0 as f64, y0 as f64, (x1 - x0) as f64, (y1 - y0) as f64))
    }
}

/// Angular difference of two folded orientations (degrees, period 180):
/// `min(d, 180 − d)` with `d = |a − b| mod 180` (vision.md §2.2).
#[inline]
pub fn fold_diff(a: f32, b: f32) -> f32 {
    let d = (a - b).abs() % 180.0;
    d.min(180.0 - d)
}

/// Fold an angle in degrees into [0, 180) (vision.md §2.1: light-on-dark and
/// dark-on-light edges look the same).
#[inline]
pub fn fold(deg: f32) -> f32 {
    let f = deg.rem_euclid(180.0);
    if f >= 180.0 {
        0.0
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_of_identical_and_disjoint_boxes() {
        let a = Region::new(0.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&a) - 1.0).abs() < 1e-12);
        assert_eq!(a.iou(&Region::new(20.0, 0.0, 5.0, 5.0)), 0.0);
        let half = Region::new(5.0, 0.0, 10.0, 10.0);
        assert!((a.iou(&half) - 50.0 / 150.0).abs() < 1e-12);
    }

    #[test]
    fn folding_treats_opposite_directions_alike() {
        assert_eq!(fold(-90.0), 90.0);
        assert!((fold(-26.57) - 153.43).abs() < 1e-3);
        assert_eq!(fold(180.0), 0.0);
        assert!((fold_diff(179.0, 1.0) - 2.0).abs() < 1e-4);
        assert_eq!(fold_diff(0.0, 90.0), 90.0);
    }

    #[test]
    fn mask_bbox_finds_filled_region() {
        let mut m = Mask::new(20, 10);
        assert!(m.bbox_of(1).is_none());
        m.fill_region(&Region::new(3.0, 2.0, 4.0, 5.0), 1);
        assert_eq!(m.bbox_of(1), Some(Region::new(3.0, 2.0, 4.0, 5.0)));
    }
}
