//! Two-dimensional transforms of real images, the engine of [`super::ncc`].
//!
//! Why not OpenCV's `dft`: at the adaptive tracker's window sizes (≈ 40–160 px) it takes
//! ≈ 3.4× as long as `rustfft` (a 108 × 108 forward transform: ≈ 81 µs with `dft` and
//! `DFT_COMPLEX_OUTPUT` on one thread against ≈ 24 µs here, from the median of five
//! whole-process runs of 20 000 transforms each), and the transforms are most of the
//! tracker's time (vision.md §3.5).
//!
//! Layout: a spectrum of an `nw × nh` image is stored column-major, `nw/2 + 1` columns
//! (the non-redundant half of each row's real transform) of `nh` values, so the column
//! transforms run as one batch on contiguous memory.

use std::sync::Arc;

use realfft::num_complex::Complex32;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};

use crate::tracker::TrackError;

/// Transform size (width, height) of the padded image.
pub type Dims = (usize, usize);

/// The four one-dimensional plans of one transform size.
struct Plan {
    dims: Dims,
    rows: Arc<dyn RealToComplex<f32>>,
    rows_back: Arc<dyn ComplexToReal<f32>>,
    columns: Arc<dyn Fft<f32>>,
    columns_back: Arc<dyn Fft<f32>>,
}

/// Plans by size and the scratch buffers, reused from call to call.
pub struct Fft2 {
    real: RealFftPlanner<f32>,
    complex: FftPlanner<f32>,
    plans: Vec<Plan>,
    line: Vec<f32>,
    half: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl Default for Fft2 {
    fn default() -> Self {
        Self {
            real: RealFftPlanner::new(),
            complex: FftPlanner::new(),
            plans: Vec::new(),
            line: Vec::new(),
            half: Vec::new(),
            scratch: Vec::new(),
        }
    }
}

impl Fft2 {
    /// The number of complex values of a spectrum at `dims`.
    pub fn spectrum_len(dims: Dims) -> usize {
        (dims.0 / 2 + 1) * dims.1
    }

    /// Index of the plans at `dims` (made on first use).
    fn plan(&mut self, dims: Dims) -> usize {
        if let Some(at) = self.plans.iter().position(|p| p.dims == dims) {
            return at;
        }
        let plan = Plan {
            dims,
            rows: self.real.plan_fft_forward(dims.0),
            rows_back: self.real.plan_fft_inverse(dims.0),
            columns: self.complex.plan_fft_forward(dims.1),
            columns_back: self.complex.plan_fft_inverse(dims.1),
        };
        let need = [
            plan.rows.get_scratch_len(),
            plan.rows_back.get_scratch_len(),
            plan.columns.get_inplace_scratch_len(),
            plan.columns_back.get_inplace_scratch_len(),
        ];
        let need = need.into_iter().max().unwrap_or(0);
        if self.scratch.len() < need {
            self.scratch.resize(need, Complex32::default());
        }
        self.plans.push(plan);
        self.plans.len() - 1
    }

    /// The spectrum of the `width`-wide row-major image `image`, zero-padded to `dims`, into
    /// `out`. `width` ≤ `dims.0` and the image's height ≤ `dims.1`.
    pub fn forward(
        &mut self,
        dims: Dims,
        image: &[f32],
        width: usize,
        out: &mut Vec<Complex32>,
    ) -> Result<(), TrackError> {
        let (nw, nh) = dims;
        let half = nw / 2 + 1;
        let plan = self.plan(dims);
        out.clear();
        out.resize(Self::spectrum_len(dims), Complex32::default());
        self.line.resize(nw, 0.0);
        self.half.resize(half, Complex32::default());
        let rows = &self.plans[plan].rows;
        for (y, row) in image.chunks_exact(width.max(1)).take(nh).enumerate() {
            self.line[..width].copy_from_slice(row);
            self.line[width..].fill(0.0);
            rows.process_with_scratch(&mut self.line, &mut self.half, &mut self.scratch)?;
            for (x, &v) in self.half.iter().enumerate() {
                out[x * nh + y] = v;
            }
        }
        self.plans[plan]
            .columns
            .process_with_scratch(out, &mut self.scratch);
        Ok(())
    }

    /// The first `rows` rows (each `dims.0` long) of the real image whose spectrum is
    /// `spectrum` (consumed as scratch), scaled so that `inverse(forward(x)) = x`.
    pub fn inverse(
        &mut self,
        dims: Dims,
        spectrum: &mut [Complex32],
        rows: usize,
        out: &mut Vec<f32>,
    ) -> Result<(), TrackError> {
        let (nw, nh) = dims;
        let half = nw / 2 + 1;
        let plan = self.plan(dims);
        self.plans[plan]
            .columns_back
            .process_with_scratch(spectrum, &mut self.scratch);
        out.clear();
        out.resize(rows * nw, 0.0);
        self.half.resize(half, Complex32::default());
        let scale = 1.0 / (nw * nh) as f32;
        let rows_back = &self.plans[plan].rows_back;
        for (y, line) in out.chunks_exact_mut(nw).enumerate() {
            for (x, v) in self.half.iter_mut().enumerate() {
                *v = spectrum[x * nh + y] * scale;
            }
            // A real image's row spectrum has real first (and, for even widths, last)
            // values; rounding leaves a trace that realfft refuses, so it is cleared.
            self.half[0].im = 0.0;
            if nw % 2 == 0 {
                self.half[half - 1].im = 0.0;
            }
            rows_back.process_with_scratch(&mut self.half, line, &mut self.scratch)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_of_forward_is_the_padded_image_at_odd_and_even_sizes() {
        let mut fft = Fft2::default();
        for dims in [(8, 6), (9, 5), (40, 40)] {
            let (w, h) = (dims.0 - 2, dims.1 - 1);
            let image: Vec<f32> = (0..w * h).map(|i| ((i * 37) % 11) as f32).collect();
            let mut spectrum = Vec::new();
            fft.forward(dims, &image, w, &mut spectrum).unwrap();
            assert_eq!(spectrum.len(), Fft2::spectrum_len(dims));
            let mut back = Vec::new();
            fft.inverse(dims, &mut spectrum, dims.1, &mut back).unwrap();
            for y in 0..dims.1 {
                for x in 0..dims.0 {
                    let want = if x < w && y < h {
                        image[y * w + x]
                    } else {
                        0.0
                    };
                    let got = back[y * dims.0 + x];
                    assert!((got - want).abs() < 1e-4, "{dims:?} ({x}, {y}): {got}");
                }
            }
        }
    }
}
