//! The target template (vision.md §2.4): the largest square centred in the
//! upper-body box, side = min(w, h). It is what acquisition compares and the
//! tracker starts from (§4), so it should hold clothing, not background.
//!
//! The graph-cut variants ([`super::cut`]) know the garment's pixels, so they
//! fit the square inside the garment instead ([`Placement`]).

use serde::{Deserialize, Serialize};

use super::geom::Region;

/// The largest square centred in `upper` (side min(w, h), same centre).
pub fn template_square(upper: &Region) -> Region {
    let side = upper.w.min(upper.h);
    Region::centred(upper.cx(), upper.cy(), side, side)
}

/// How the graph-cut variants place the template in the garment mask.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// Centred on the garment's centroid, shrunk by 10 % steps until it is
    /// `fill` garment (`ghd-cut`, `ghd-cut-faces`).
    Centroid,
    /// The largest square anywhere in the upper-body box that is `fill`
    /// garment and whose centre is not below a given row (the chest limit);
    /// among equal sides the purest. Why: a garment that leaked into the
    /// trousers or a bag pulls the centroid down onto the leak, where a
    /// centred square mixes both.
    Largest,
}

/// A 0/non-zero mask of `w × h` with its summed-area table for O(1) box counts.
pub struct MaskCounts {
    w: usize,
    h: usize,
    sums: Vec<u32>,
}

impl MaskCounts {
    /// The summed-area table of `m` (row-major, `w × h`).
    pub fn new(m: &[u8], w: usize, h: usize) -> Self {
        let stride = w + 1;
        let mut sums = vec![0u32; stride * (h + 1)];
        for y in 0..h {
            let mut row = 0u32;
            for x in 0..w {
                row += u32::from(m[y * w + x] != 0);
                sums[(y + 1) * stride + x + 1] = sums[y * stride + x + 1] + row;
            }
        }
        Self { w, h, sums }
    }

    /// Set pixels in the half-open box [x0, x1) × [y0, y1) (inside the mask).
    pub fn count(&self, x0: usize, y0: usize, x1: usize, y1: usize) -> u32 {
        let s = self.w + 1;
        let at = |x: usize, y: usize| self.sums[y * s + x];
        at(x1, y1) + at(x0, y0) - at(x1, y0) - at(x0, y1)
    }

    /// Share of the square (cx, cy, side), clipped to the mask, that is set.
    pub fn share(&self, cx: f64, cy: f64, side: f64) -> f64 {
        let (x0, y0, x1, y1) = Region::centred(cx, cy, side, side).pixel_bounds(self.w, self.h);
        let total = ((x1 - x0) * (y1 - y0)).max(1);
        f64::from(self.count(x0, y0, x1, y1)) / total as f64
    }
}

/// The template square for a garment mask `m` (`w × h`, working pixels)
/// inside the box `upper` (pixel bounds, exclusive ends), at least `fill`
/// garment; with [`Placement::Largest`] its centre stays at or above `max_cy`.
pub fn template_in(
    m: &[u8],
    (w, h): (usize, usize),
    upper: (usize, usize, usize, usize),
    fill: f64,
    placement: Placement,
    max_cy: f64,
) -> Region {
    let counts = MaskCounts::new(m, w, h);
    match placement {
        Placement::Centroid => centroid_square(m, w, &counts, upper, fill),
        Placement::Largest => largest_square(&counts, upper, fill, max_cy)
            .unwrap_or_else(|| centroid_square(m, w, &counts, upper, fill)),
    }
}

/// The square centred on the garment's centroid in `upper`, shrunk by 10 % steps to `fill`.
fn centroid_square(
    m: &[u8],
    w: usize,
    counts: &MaskCounts,
    upper: (usize, usize, usize, usize),
    fill: f64,
) -> Region {
    let (x0, y0, x1, y1) = upper;
    let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
    for y in y0..y1 {
        for x in x0..x1 {
            if m[y * w + x] != 0 {
                sx += x as f64 + 0.5;
                sy += y as f64 + 0.5;
                n += 1.0;
            }
        }
    }
    let (bw, bh) = ((x1 - x0) as f64, (y1 - y0) as f64);
    let (cx, cy) = if n > 0.0 {
        (sx / n, sy / n)
    } else {
        (x0 as f64 + bw / 2.0, y0 as f64 + bh / 2.0)
    };
    let mut side = bw.min(bh);
    while side > 4.0 && counts.share(cx, cy, side) < fill {
        side *= 0.9;
    }
    Region::centred(cx, cy, side, side)
}

/// The largest square inside `upper` with centre row ≤ `max_cy` that is at
/// least `fill` set (sides shrink by 5 % steps, centres on a grid of side/8),
/// the purest among equals; None when not even a 4-px square qualifies.
fn largest_square(
    counts: &MaskCounts,
    upper: (usize, usize, usize, usize),
    fill: f64,
    max_cy: f64,
) -> Option<Region> {
    let (x0, y0, x1, y1) = upper;
    let (bw, bh) = ((x1 - x0) as f64, (y1 - y0) as f64);
    let mut side = bw.min(bh);
    while side >= 4.0 {
        let step = (side / 8.0).max(1.0);
        let half = side / 2.0;
        let mut best: Option<(f64, f64, f64)> = None;
        let mut cy = y0 as f64 + half;
        while cy <= y1 as f64 - half + 1e-9 && cy <= max_cy {
            let mut cx = x0 as f64 + half;
            while cx <= x1 as f64 - half + 1e-9 {
                let s = counts.share(cx, cy, side);
                if s >= fill && best.is_none_or(|b| s > b.0) {
                    best = Some((s, cx, cy));
                }
                cx += step;
            }
            cy += step;
        }
        if let Some((_, cx, cy)) = best {
            return Some(Region::centred(cx, cy, side, side));
        }
        side *= 0.95;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_is_centred_and_as_large_as_the_short_side() {
        let t = template_square(&Region::new(10.0, 20.0, 40.0, 100.0));
        assert_eq!(t, Region::new(10.0, 50.0, 40.0, 40.0));
        let t = template_square(&Region::new(0.0, 0.0, 90.0, 30.0));
        assert_eq!(t, Region::new(30.0, 0.0, 30.0, 30.0));
    }

    #[test]
    fn counts_match_a_direct_count() {
        let (w, h) = (7, 5);
        let m: Vec<u8> = (0..w * h).map(|i| u8::from(i % 3 == 0)).collect();
        let c = MaskCounts::new(&m, w, h);
        let direct = (1..4)
            .flat_map(|y| (2..6).map(move |x| (x, y)))
            .filter(|&(x, y)| m[y * w + x] != 0)
            .count() as u32;
        assert_eq!(c.count(2, 1, 6, 4), direct);
        assert_eq!(
            c.count(0, 0, w, h),
            m.iter().filter(|&&v| v != 0).count() as u32
        );
    }

    /// A 20-wide garment column inside a 60 × 60 box.
    fn column() -> (Vec<u8>, usize, usize) {
        let (w, h) = (60, 60);
        let mut m = vec![0u8; w * h];
        for y in 0..h {
            m[y * w + 20..y * w + 40].fill(255);
        }
        (m, w, h)
    }

    #[test]
    fn centroid_template_shrinks_until_it_is_mostly_garment() {
        let (m, w, h) = column();
        let t = template_in(&m, (w, h), (0, 0, 60, 60), 0.9, Placement::Centroid, 0.0);
        assert!((t.cx() - 30.0).abs() < 1e-9, "{t:?}");
        assert!(t.w <= 22.3 && t.w >= 17.0, "{t:?}");
        assert!(MaskCounts::new(&m, w, h).share(t.cx(), t.cy(), t.w) >= 0.9);
    }

    #[test]
    fn largest_template_avoids_a_leak_that_pulls_the_centroid_down() {
        // A 30 × 30 chest block on top of a wide, 40-row-tall leak of thin stripes.
        let (w, h) = (80, 80);
        let mut m = vec![0u8; w * h];
        for y in 5..35 {
            m[y * w + 25..y * w + 55].fill(255);
        }
        for y in (35..80).step_by(2) {
            m[y * w..y * w + w].fill(255);
        }
        let upper = (0, 0, 80, 80);
        let centroid = template_in(&m, (w, h), upper, 0.9, Placement::Centroid, 80.0);
        let largest = template_in(&m, (w, h), upper, 0.9, Placement::Largest, 80.0);
        let inside =
            |t: &Region| t.intersect(&Region::new(25.0, 5.0, 30.0, 30.0)).area() / t.area();
        assert!(largest.w >= 25.0 && inside(&largest) > 0.85, "{largest:?}");
        assert!(largest.w > centroid.w, "{largest:?} vs {centroid:?}");
        // The chest limit keeps the centre up even when a lower spot were larger.
        let limited = template_in(&m, (w, h), upper, 0.9, Placement::Largest, 15.0);
        assert!(limited.cy() <= 15.0 + 1e-9, "{limited:?}");
    }
}
