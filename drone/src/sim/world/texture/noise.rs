//! Deterministic procedural noise for textures (nothing is downloaded; the seed fixes
//! every texel).

/// SplitMix64 finaliser: a fast, well-mixed hash of one 64-bit word.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hash of an integer lattice point to [0, 1).
pub fn hash2(ix: i64, iy: i64, seed: u64) -> f64 {
    let h = mix(seed ^ mix((ix as u64).wrapping_mul(0x1F1F_1F1F) ^ mix(iy as u64)));
    (h >> 11) as f64 / (1u64 << 53) as f64
}

/// Smooth value noise in [0, 1) with unit lattice spacing.
pub fn value(x: f64, y: f64, seed: u64) -> f64 {
    let (fx, fy) = (x.floor(), y.floor());
    let (ix, iy) = (fx as i64, fy as i64);
    let (tx, ty) = (smooth(x - fx), smooth(y - fy));
    let a = hash2(ix, iy, seed);
    let b = hash2(ix + 1, iy, seed);
    let c = hash2(ix, iy + 1, seed);
    let d = hash2(ix + 1, iy + 1, seed);
    let top = a + (b - a) * tx;
    let bot = c + (d - c) * tx;
    top + (bot - top) * ty
}

fn smooth(t: f64) -> f64 {
    t * t * (3.0 - 2.0 * t)
}

/// Fractal sum of `octaves` value-noise layers starting at feature size `scale`
/// (same units as x, y), centred on 0 with amplitude ≈ ±0.5.
pub fn fbm(x: f64, y: f64, scale: f64, octaves: u32, seed: u64) -> f64 {
    let (mut sum, mut amp, mut freq, mut norm) = (0.0, 1.0, 1.0 / scale, 0.0);
    for o in 0..octaves {
        sum += amp * (value(x * freq, y * freq, seed.wrapping_add(u64::from(o))) - 0.5);
        norm += amp;
        amp *= 0.5;
        freq *= 2.0;
    }
    sum / norm
}

/// A seeded stream of uniform numbers for layout decisions (building widths, colours).
pub struct Stream {
    state: u64,
}

impl Stream {
    /// A stream for `seed`.
    pub fn new(seed: u64) -> Stream {
        Stream { state: mix(seed) }
    }

    /// Next uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.state = mix(self.state);
        (self.state >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// One element of `items`.
    pub fn pick<'a, T>(&mut self, items: &'a [T]) -> &'a T {
        let i = (self.next_f64() * items.len() as f64) as usize;
        &items[i.min(items.len() - 1)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_is_deterministic_bounded_and_seed_dependent() {
        let a = fbm(1.3, 2.7, 0.5, 4, 9);
        assert_eq!(a, fbm(1.3, 2.7, 0.5, 4, 9));
        assert_ne!(a, fbm(1.3, 2.7, 0.5, 4, 10));
        for i in 0..1000 {
            let v = value(i as f64 * 0.37, i as f64 * 0.11, 3);
            assert!((0.0..1.0).contains(&v));
        }
        let mut s = Stream::new(1);
        let x = s.range(2.0, 3.0);
        assert!((2.0..3.0).contains(&x));
    }
}
