//! Stage 1 of GHD: scaled gradient maps (vision.md §2.1).
//!
//! Central differences give `G_x`, `G_y`; the magnitude and the folded
//! orientation `θ = atan2(−G_y, G_x) mod 180` describe an edge without caring
//! whether it is light-on-dark or dark-on-light. The eight scaled maps are
//! built by max pooling over `1/α × 1/α` blocks, for the magnitude and for the
//! four half-wave components `X⁺, X⁻, Y⁺, Y⁻`, from which the scaled
//! orientation is `atan2(Y⁺ − Y⁻, X⁺ − X⁻)`. Max pooling is associative, so
//! the maps for 4, 8, 16 are pooled from 2 and those for 6, 12, 24 from 3:
//! exactly the same values as pooling the full-size image, at a fraction of
//! the cost. The first two levels are pooled straight from `G_x`, `G_y` and
//! the magnitude (no full-size half-wave planes), and the full-size
//! orientation — needed only by the debug panel — is computed on demand
//! ([`Gradients::orientation`]): together this halved the stage's time.

use super::geom::{fold, Plane};

/// The block sizes `1/α` of the eight scaled maps (vision.md §2.1:
/// α ∈ {1/2, 1/3, 1/4, 1/6, 1/8, 1/12, 1/16, 1/24}).
pub const STEPS: [usize; 8] = [2, 3, 4, 6, 8, 12, 16, 24];

/// Full-resolution gradients of the working image.
#[derive(Debug, Clone, Default)]
pub struct Gradients {
    /// `G_x` by the kernel [−1 0 1] (0 on the border).
    pub gx: Plane,
    /// `G_y` by the transposed kernel (y down; 0 on the border).
    pub gy: Plane,
    /// Magnitude `√(G_x² + G_y²)`.
    pub magnitude: Plane,
}

impl Gradients {
    /// Folded full-size orientation θ = atan2(−G_y, G_x) mod 180 in degrees (§2.1);
    /// computed on demand since only the debug panel shows it.
    pub fn orientation(&self) -> Plane {
        let data = self
            .gx
            .data
            .iter()
            .zip(&self.gy.data)
            .map(|(&dx, &dy)| fold((-dy).atan2(dx).to_degrees()))
            .collect();
        Plane {
            w: self.gx.w,
            h: self.gx.h,
            data,
        }
    }
}

/// One scaled map: magnitude and folded orientation per block.
#[derive(Debug, Clone, Default)]
pub struct ScaledMap {
    /// Block size `1/α` in working pixels.
    pub step: usize,
    /// Max-pooled magnitude.
    pub magnitude: Plane,
    /// Folded orientation from the max-pooled half-wave components, degrees.
    pub orientation: Plane,
    /// `R`: the largest magnitude of this map (used by the weighted difference, §2.2).
    pub max_magnitude: f32,
}

/// Max-pooled magnitude and half-wave components at one block size.
struct Pooled {
    step: usize,
    w: usize,
    h: usize,
    /// Channels: magnitude, X⁺, X⁻, Y⁺, Y⁻ (Y measured upwards, i.e. from −G_y).
    ch: [Vec<f32>; 5],
}

/// Central-difference gradients of a grey plane (values 0–255).
pub fn gradients(grey: &Plane) -> Gradients {
    let (w, h) = (grey.w, grey.h);
    let mut gx = Plane::filled(w, h, 0.0);
    let mut gy = Plane::filled(w, h, 0.0);
    let mut magnitude = Plane::filled(w, h, 0.0);
    for y in 1..h.saturating_sub(1) {
        for x in 1..w.saturating_sub(1) {
            let i = y * w + x;
            let dx = grey.data[i + 1] - grey.data[i - 1];
            let dy = grey.data[i + w] - grey.data[i - w];
            gx.data[i] = dx;
            gy.data[i] = dy;
            magnitude.data[i] = (dx * dx + dy * dy).sqrt();
        }
    }
    Gradients { gx, gy, magnitude }
}

/// Max-pool the full-size gradients by `k × k` blocks straight into the five
/// channels (the same values as [`pool`] over full-size half-wave planes).
fn pool_gradients(g: &Gradients, k: usize) -> Pooled {
    let (fw, w, h) = (g.gx.w, g.gx.w / k, g.gx.h / k);
    let mut ch: [Vec<f32>; 5] = Default::default();
    for c in ch.iter_mut() {
        *c = vec![0.0; w * h];
    }
    for by in 0..h {
        for bx in 0..w {
            let mut m = [0.0f32; 5];
            for y in by * k..by * k + k {
                let i0 = y * fw + bx * k;
                for i in i0..i0 + k {
                    let (dx, dy) = (g.gx.data[i], g.gy.data[i]);
                    m[0] = m[0].max(g.magnitude.data[i]);
                    m[1] = m[1].max(dx);
                    m[2] = m[2].max(-dx);
                    m[3] = m[3].max(-dy);
                    m[4] = m[4].max(dy);
                }
            }
            for (c, v) in ch.iter_mut().zip(m) {
                c[by * w + bx] = v;
            }
        }
    }
    Pooled { step: k, w, h, ch }
}

#[cfg(test)]
fn full_resolution(g: &Gradients) -> Pooled {
    let n = g.gx.data.len();
    let mut ch: [Vec<f32>; 5] = Default::default();
    for c in ch.iter_mut() {
        c.reserve_exact(n);
    }
    for i in 0..n {
        let (dx, up) = (g.gx.data[i], -g.gy.data[i]);
        ch[0].push(g.magnitude.data[i]);
        ch[1].push(dx.max(0.0));
        ch[2].push((-dx).max(0.0));
        ch[3].push(up.max(0.0));
        ch[4].push((-up).max(0.0));
    }
    Pooled {
        step: 1,
        w: g.gx.w,
        h: g.gx.h,
        ch,
    }
}

/// Max-pool `src` by `k × k` blocks (only complete blocks are kept).
fn pool(src: &Pooled, k: usize) -> Pooled {
    let (w, h) = (src.w / k, src.h / k);
    let mut ch: [Vec<f32>; 5] = Default::default();
    for (c, s) in ch.iter_mut().zip(src.ch.iter()) {
        *c = vec![0.0; w * h];
        for by in 0..h {
            for y in by * k..by * k + k {
                let row = &s[y * src.w..y * src.w + w * k];
                let out = &mut c[by * w..by * w + w];
                for (bx, o) in out.iter_mut().enumerate() {
                    let m = row[bx * k..bx * k + k].iter().copied().fold(0.0, f32::max);
                    *o = o.max(m);
                }
            }
        }
    }
    Pooled {
        step: src.step * k,
        w,
        h,
        ch,
    }
}

fn to_map(p: &Pooled) -> ScaledMap {
    let magnitude = Plane {
        w: p.w,
        h: p.h,
        data: p.ch[0].clone(),
    };
    let data = (0..p.w * p.h)
        .map(|i| {
            fold(
                (p.ch[3][i] - p.ch[4][i])
                    .atan2(p.ch[1][i] - p.ch[2][i])
                    .to_degrees(),
            )
        })
        .collect();
    let max_magnitude = magnitude.max();
    ScaledMap {
        step: p.step,
        magnitude,
        orientation: Plane {
            w: p.w,
            h: p.h,
            data,
        },
        max_magnitude,
    }
}

/// The eight scaled maps in the order of [`STEPS`] (maps of an image smaller
/// than a block are empty, `0 × 0`).
pub fn scaled_maps(g: &Gradients) -> Vec<ScaledMap> {
    let mut maps = Vec::with_capacity(STEPS.len());
    // Chains 2 → 4 → 8 → 16 and 3 → 6 → 12 → 24 (each pools the previous by 2).
    for (first, k) in [(2usize, 3usize), (3, 3)] {
        let mut cur = pool_gradients(g, first);
        maps.push(to_map(&cur));
        for _ in 0..k {
            cur = pool(&cur, 2);
            maps.push(to_map(&cur));
        }
    }
    maps.sort_by_key(|m| m.step);
    maps
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Plane {
        let data = (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .map(|(x, y)| f(x, y))
            .collect();
        Plane { w, h, data }
    }

    #[test]
    fn vertical_edge_has_orientation_zero_and_horizontal_edge_ninety() {
        let g = gradients(&plane(8, 8, |x, _| if x >= 4 { 200.0 } else { 0.0 }));
        assert_eq!(g.orientation().at(4, 4), 0.0);
        assert_eq!(g.magnitude.at(4, 4), 200.0);
        // Dark-on-light looks the same as light-on-dark (folded).
        let g = gradients(&plane(8, 8, |_, y| if y >= 4 { 0.0 } else { 200.0 }));
        assert_eq!(g.orientation().at(4, 4), 90.0);
        let g = gradients(&plane(8, 8, |_, y| if y >= 4 { 200.0 } else { 0.0 }));
        assert_eq!(g.orientation().at(4, 4), 90.0);
    }

    #[test]
    fn chained_pooling_equals_direct_pooling() {
        let g = gradients(&plane(101, 77, |x, y| ((x * 7 + y * 13) % 29) as f32 * 8.0));
        let maps = scaled_maps(&g);
        assert_eq!(
            maps.iter().map(|m| m.step).collect::<Vec<_>>(),
            STEPS.to_vec()
        );
        let full = full_resolution(&g);
        for k in [2, 3] {
            let (a, b) = (pool(&full, k), pool_gradients(&g, k));
            assert_eq!((a.w, a.h, a.ch), (b.w, b.h, b.ch), "first level {k}");
        }
        for m in &maps {
            let direct = to_map(&pool(&full, m.step));
            assert_eq!(direct.magnitude, m.magnitude, "step {}", m.step);
            assert_eq!(direct.orientation, m.orientation, "step {}", m.step);
        }
    }

    #[test]
    fn pooled_orientation_uses_max_not_sum() {
        // A block with one strong rightward and one weak leftward gradient keeps
        // X⁺ − X⁻ = strong − weak (sums would give the same here, so add a second
        // weak one: max pooling ignores it, summing would not).
        let mut gx = Plane::filled(2, 2, 0.0);
        gx.data = vec![10.0, -3.0, -3.0, 0.0];
        let g = Gradients {
            magnitude: Plane {
                w: 2,
                h: 2,
                data: vec![10.0, 3.0, 3.0, 0.0],
            },
            gy: Plane::filled(2, 2, 0.0),
            gx,
        };
        let p = pool(&full_resolution(&g), 2);
        assert_eq!(p.ch[1][0], 10.0);
        assert_eq!(p.ch[2][0], 3.0);
        assert_eq!(to_map(&p).magnitude.at(0, 0), 10.0);
    }

    #[test]
    fn tiny_images_give_empty_maps() {
        let g = gradients(&plane(1, 1, |_, _| 5.0));
        let maps = scaled_maps(&g);
        assert_eq!(maps.len(), 8);
        assert!(maps.iter().all(|m| m.magnitude.data.is_empty()));
    }
}
