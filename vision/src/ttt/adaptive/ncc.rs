//! Normalised cross-correlation (OpenCV's `TM_CCOEFF_NORMED`, the I of vision.md §3.1) of one
//! search window against both tiers' templates through one spectrum of the window.
//!
//! Why not `matchTemplate`: it transforms the window again for every template and the
//! template on every call. The adaptive tracker matches two templates (tier 1 and tier 2) in
//! four windows per frame (the search and three scales), and those calls were nine tenths of
//! its time (vision.md §3.5). Here each channel of the window is transformed once per window
//! ([`Fft2`]) and each template's spectrum is kept until the template changes; the products
//! of all channels are summed in the frequency domain, so each template costs one inverse
//! transform.
//!
//! The values are those of `TM_CCOEFF_NORMED` for a multi-channel image (to float rounding):
//! the numerator sums the zero-mean template's correlation over the channels, the
//! denominator is the template's norm times the window's, each channel's mean removed, and
//! the result is clamped the way OpenCV does it (`|num| < t` divides, up to 1.125·t
//! saturates to ±1, beyond that 0).

use opencv::core::{self, Mat, Scalar, Size};
use opencv::prelude::*;
use realfft::num_complex::Complex32;

use super::fft2::{Dims, Fft2};
use crate::tracker::TrackError;

/// Below this summed channel variance a template is flat: every window matches it (I = 1),
/// as in OpenCV.
const FLAT: f64 = f64::EPSILON;

/// The channel planes of an f32 image, each row-major and deinterleaved (`split` is
/// OpenCV's SIMD split, reused between calls). Split, then copy: a one-pass deinterleave
/// in Rust (`at_row` of `Vec3f`, pushed per pixel) made `Correlator::load` of a 100×100
/// BGR window ≈ 8 % slower (median of 7 whole-process runs of 20 000 loads each).
fn planes(
    image: &Mat,
    split: &mut core::Vector<Mat>,
    out: &mut Vec<Vec<f32>>,
) -> Result<(), TrackError> {
    if image.depth() != core::CV_32F {
        return Err(TrackError::Config("NCC needs an f32 image".into()));
    }
    core::split(image, split)?;
    out.resize_with(split.len(), Vec::new);
    for (plane, mat) in out.iter_mut().zip(split.iter()) {
        plane.clear();
        plane.extend_from_slice(mat.data_typed::<f32>()?);
    }
    Ok(())
}

/// The transform size for a `w`×`h` window: each side rounded up to a 2·3·5-smooth length.
fn dims_for(w: i32, h: i32) -> Result<Dims, TrackError> {
    Ok((
        core::get_optimal_dft_size(w)? as usize,
        core::get_optimal_dft_size(h)? as usize,
    ))
}

/// One transform size's channel spectra of a template.
struct Spectra {
    dims: Dims,
    /// One spectrum per channel.
    channels: Vec<Vec<Complex32>>,
    /// Whether `channels` belong to the current image ([`Template::replace`] clears it and
    /// keeps the buffers).
    current: bool,
}

/// A template's zero-mean channels, norm and spectra per transform size.
pub struct Template {
    /// The template as given.
    image: Mat,
    /// Zero-mean channel planes, row-major.
    planes: Vec<Vec<f32>>,
    split: core::Vector<Mat>,
    /// ‖T − mean‖ over all channels.
    norm: f64,
    /// Spectra by transform size.
    spectra: Vec<Spectra>,
}

impl Template {
    /// The template `t` (f32, one or more channels).
    pub fn new(t: Mat) -> Result<Self, TrackError> {
        let mut me = Self {
            image: Mat::default(),
            planes: Vec::new(),
            split: core::Vector::new(),
            norm: 0.0,
            spectra: Vec::new(),
        };
        me.replace(t)?;
        Ok(me)
    }

    /// Make `t` the template, reusing the buffers (tier 2 changes every learning frame), and
    /// give back the previous image.
    pub fn replace(&mut self, t: Mat) -> Result<Mat, TrackError> {
        planes(&t, &mut self.split, &mut self.planes)?;
        let mut energy = 0.0;
        for plane in &mut self.planes {
            let n = plane.len().max(1) as f64;
            let mean = plane.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
            for v in plane.iter_mut() {
                *v = (f64::from(*v) - mean) as f32;
                energy += f64::from(*v).powi(2);
            }
        }
        self.norm = energy.sqrt();
        for s in &mut self.spectra {
            s.current = false;
        }
        Ok(std::mem::replace(&mut self.image, t))
    }

    /// The template as given.
    pub fn image(&self) -> &Mat {
        &self.image
    }

    /// The channel spectra at transform size `dims` (computed on first use after a change).
    fn spectra(&mut self, dims: Dims, fft: &mut Fft2) -> Result<&[Vec<Complex32>], TrackError> {
        let at = match self.spectra.iter().position(|s| s.dims == dims) {
            Some(at) => at,
            None => {
                self.spectra.push(Spectra {
                    dims,
                    channels: Vec::new(),
                    current: false,
                });
                self.spectra.len() - 1
            }
        };
        let entry = &mut self.spectra[at];
        if !entry.current {
            let width = self.image.cols() as usize;
            entry.channels.resize_with(self.planes.len(), Vec::new);
            for (plane, spectrum) in self.planes.iter().zip(&mut entry.channels) {
                fft.forward(dims, plane, width, spectrum)?;
            }
            entry.current = true;
        }
        Ok(&entry.channels)
    }
}

/// One window's spectra and the window norm at every template position, with the buffers
/// reused from window to window.
#[derive(Default)]
pub struct Correlator {
    fft: Fft2,
    /// Transform size of the loaded window.
    dims: Dims,
    /// Template size the window was loaded for.
    tsize: Size,
    /// Size of the result map (window − template + 1).
    result: Size,
    split: core::Vector<Mat>,
    planes: Vec<Vec<f32>>,
    spectra: Vec<Vec<Complex32>>,
    energy: Energy,
    acc: Vec<Complex32>,
    corr: Vec<f32>,
}

impl Correlator {
    /// Load `window` (f32, the templates' channel count) for templates of `tsize`.
    pub fn load(&mut self, window: &Mat, tsize: Size) -> Result<(), TrackError> {
        let (w, h) = (window.cols(), window.rows());
        if w < tsize.width || h < tsize.height || tsize.width < 1 || tsize.height < 1 {
            return Err(TrackError::Config(format!(
                "window {w}×{h} smaller than the template {}×{}",
                tsize.width, tsize.height
            )));
        }
        self.tsize = tsize;
        self.result = Size::new(w - tsize.width + 1, h - tsize.height + 1);
        self.dims = dims_for(w, h)?;
        planes(window, &mut self.split, &mut self.planes)?;
        self.spectra.resize_with(self.planes.len(), Vec::new);
        let rw = self.result.width as usize;
        self.energy
            .start((w * h) as usize, self.result.area() as usize);
        for (plane, spectrum) in self.planes.iter().zip(&mut self.spectra) {
            self.fft.forward(self.dims, plane, w as usize, spectrum)?;
            self.energy.add_channel(plane, w as usize, tsize, rw);
        }
        self.energy.finish(w as usize, tsize, rw);
        Ok(())
    }

    /// The NCC map of the loaded window against `t` into `out` (f32, result-sized).
    pub fn ncc(&mut self, t: &mut Template, out: &mut Mat) -> Result<(), TrackError> {
        let (rw, rh) = (self.result.width, self.result.height);
        let tsize = t.image.size()?;
        if tsize != self.tsize {
            return Err(TrackError::Config(format!(
                "template {}×{}, window loaded for {}×{}",
                tsize.width, tsize.height, self.tsize.width, self.tsize.height
            )));
        }
        if t.planes.len() != self.planes.len() {
            return Err(TrackError::Config(format!(
                "template has {} channels, window {}",
                t.planes.len(),
                self.planes.len()
            )));
        }
        if t.norm * t.norm < FLAT {
            *out = Mat::new_rows_cols_with_default(rh, rw, core::CV_32F, Scalar::all(1.0))?;
            return Ok(());
        }
        let norm = t.norm;
        let spectra = t.spectra(self.dims, &mut self.fft)?;
        self.acc.clear();
        self.acc
            .resize(Fft2::spectrum_len(self.dims), Complex32::default());
        for (window, template) in self.spectra.iter().zip(spectra) {
            for ((a, &w), &t) in self.acc.iter_mut().zip(window).zip(template) {
                *a += w * t.conj();
            }
        }
        self.fft
            .inverse(self.dims, &mut self.acc, rh as usize, &mut self.corr)?;
        if out.rows() != rh || out.cols() != rw || out.typ() != core::CV_32F {
            *out = Mat::new_rows_cols_with_default(rh, rw, core::CV_32F, Scalar::all(0.0))?;
        }
        let (rw, nw) = (rw as usize, self.dims.0);
        for (y, norms) in self.energy.norm.chunks_exact(rw).enumerate() {
            let corr = &self.corr[y * nw..y * nw + rw];
            for ((o, &num), &wn) in out
                .at_row_mut::<f32>(y as i32)?
                .iter_mut()
                .zip(corr)
                .zip(norms)
            {
                *o = normalised(f64::from(num), wn * norm) as f32;
            }
        }
        Ok(())
    }
}

/// The window's norm at every template position, with its integral images.
#[derive(Default)]
struct Energy {
    /// Per result position, ‖window − its channel means‖ over all channels (built up by
    /// [`Energy::add_channel`] and [`Energy::finish`]).
    norm: Vec<f64>,
    /// Per pixel, the sum of the squares of its channels.
    squares: Vec<f32>,
    integral: Vec<f64>,
}

impl Energy {
    /// Start a window of `pixels` pixels and `positions` result positions.
    fn start(&mut self, pixels: usize, positions: usize) {
        self.norm.clear();
        self.norm.resize(positions, 0.0);
        self.squares.clear();
        self.squares.resize(pixels, 0.0);
    }

    /// Take one channel's (Σx)²/n over every template-sized box (`rw` boxes a row) of the
    /// `w`-wide row-major `plane`, and add its squares to the pixels'.
    fn add_channel(&mut self, plane: &[f32], w: usize, tsize: Size, rw: usize) {
        for (q, &v) in self.squares.iter_mut().zip(plane) {
            *q += v * v;
        }
        integrate(plane, w, &mut self.integral);
        let area = f64::from(tsize.width * tsize.height);
        boxes(&self.integral, w, tsize, rw, &mut self.norm, |e, s| {
            *e -= s * s / area
        });
    }

    /// Add the boxes' sums of squares and take the root.
    fn finish(&mut self, w: usize, tsize: Size, rw: usize) {
        integrate(&self.squares, w, &mut self.integral);
        boxes(&self.integral, w, tsize, rw, &mut self.norm, |e, q| {
            *e = (*e + q).max(0.0).sqrt()
        });
    }
}

/// The integral image ((w + 1)·(h + 1), a zero first row and column) of the `w`-wide
/// row-major `plane`, in f64 (sums of squares of 8-bit values overflow f32's precision).
fn integrate(plane: &[f32], w: usize, out: &mut Vec<f64>) {
    let stride = w + 1;
    let h = plane.len() / w.max(1);
    out.clear();
    out.resize(stride * (h + 1), 0.0);
    for (y, row) in plane.chunks_exact(w.max(1)).enumerate() {
        let (done, rest) = out.split_at_mut((y + 1) * stride);
        let up = &done[y * stride + 1..];
        let mut run = 0.0;
        for ((here, &above), &v) in rest[1..stride].iter_mut().zip(up).zip(row) {
            run += f64::from(v);
            *here = above + run;
        }
    }
}

/// Call `f` with each result position's value and the sum of its template-sized box, from
/// the integral image of a `w`-wide image.
fn boxes(
    integral: &[f64],
    w: usize,
    tsize: Size,
    rw: usize,
    values: &mut [f64],
    f: impl Fn(&mut f64, f64),
) {
    let stride = w + 1;
    let (tw, th) = (tsize.width as usize, tsize.height as usize);
    for (y, row) in values.chunks_exact_mut(rw.max(1)).enumerate() {
        let top = &integral[y * stride..];
        let bottom = &integral[(y + th) * stride..];
        let corners = top
            .iter()
            .zip(&top[tw..])
            .zip(bottom.iter().zip(&bottom[tw..]));
        for (v, ((tl, tr), (bl, br))) in row.iter_mut().zip(corners) {
            f(v, br - bl - tr + tl);
        }
    }
}

/// OpenCV's normalisation of a `TM_CCOEFF_NORMED` numerator by its denominator `t`.
fn normalised(num: f64, t: f64) -> f64 {
    if num.abs() < t {
        num / t
    } else if num.abs() < t * 1.125 {
        num.signum()
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::Rect;
    use opencv::imgproc;

    /// A textured f32 image of `channels` channels.
    fn image(cols: i32, rows: i32, channels: i32, seed: u64) -> Mat {
        let bgr = crate::ttt::synthetic::texture(cols, rows, seed, 5, 1.5).unwrap();
        let mut f = Mat::default();
        if channels == 1 {
            let mut grey = Mat::default();
            imgproc::cvt_color_def(&bgr, &mut grey, imgproc::COLOR_BGR2GRAY).unwrap();
            grey.convert_to(&mut f, core::CV_32F, 1.0, 0.0).unwrap();
        } else {
            bgr.convert_to(&mut f, core::CV_32F, 1.0, 0.0).unwrap();
        }
        f
    }

    /// Largest difference between our map and OpenCV's for `window` against `templ`.
    fn worst(window: &Mat, templ: &Mat) -> f64 {
        let mut want = Mat::default();
        imgproc::match_template_def(window, templ, &mut want, imgproc::TM_CCOEFF_NORMED).unwrap();
        let mut c = Correlator::default();
        c.load(window, templ.size().unwrap()).unwrap();
        let mut got = Mat::default();
        c.ncc(&mut Template::new(templ.clone()).unwrap(), &mut got)
            .unwrap();
        assert_eq!(got.size().unwrap(), want.size().unwrap());
        let mut diff = Mat::default();
        core::absdiff(&got, &want, &mut diff).unwrap();
        let mut max = 0.0;
        core::min_max_loc(&diff, None, Some(&mut max), None, None, &core::no_array()).unwrap();
        max
    }

    #[test]
    fn the_map_is_opencvs_for_grey_and_colour_at_any_window_size() {
        for channels in [1, 3] {
            for (w, h) in [(96, 96), (38, 38), (71, 53)] {
                let window = image(w, h, channels, 7);
                let templ = image(32, 30, channels, 11);
                let d = worst(&window, &templ);
                assert!(d < 1e-4, "{channels} channels, {w}×{h}: off by {d}");
                // The template cut from the window itself peaks at 1 where it was cut.
                let cut = Mat::roi(&window, Rect::new(5, 4, 32, 30))
                    .unwrap()
                    .try_clone()
                    .unwrap();
                let mut c = Correlator::default();
                c.load(&window, Size::new(32, 30)).unwrap();
                let mut map = Mat::default();
                c.ncc(&mut Template::new(cut).unwrap(), &mut map).unwrap();
                let at = *map.at_2d::<f32>(4, 5).unwrap();
                assert!((at - 1.0).abs() < 1e-4, "{channels} channels: {at}");
            }
        }
    }

    #[test]
    fn a_replaced_template_matches_like_a_new_one() {
        let window = image(60, 50, 3, 7);
        let (first, second) = (image(20, 16, 3, 11), image(20, 16, 3, 12));
        let mut c = Correlator::default();
        c.load(&window, Size::new(20, 16)).unwrap();
        let mut t = Template::new(first.clone()).unwrap();
        let mut before = Mat::default();
        c.ncc(&mut t, &mut before).unwrap();
        let old = t.replace(second.clone()).unwrap();
        assert_eq!(
            core::norm2_def(&old, &first).unwrap(),
            0.0,
            "the old image back"
        );
        let (mut replaced, mut fresh) = (Mat::default(), Mat::default());
        c.ncc(&mut t, &mut replaced).unwrap();
        c.ncc(&mut Template::new(second).unwrap(), &mut fresh)
            .unwrap();
        assert_eq!(core::norm2_def(&replaced, &fresh).unwrap(), 0.0);
        assert!(
            core::norm2_def(&replaced, &before).unwrap() > 1.0,
            "not the old spectra"
        );
    }

    #[test]
    fn a_flat_template_matches_everywhere_and_a_channel_mismatch_is_refused() {
        let window = image(40, 40, 3, 3);
        let flat = Mat::new_rows_cols_with_default(8, 8, core::CV_32FC3, Scalar::all(9.0)).unwrap();
        let mut c = Correlator::default();
        c.load(&window, Size::new(8, 8)).unwrap();
        let mut map = Mat::default();
        c.ncc(&mut Template::new(flat).unwrap(), &mut map).unwrap();
        let (mut lo, mut hi) = (0.0, 0.0);
        core::min_max_loc(
            &map,
            Some(&mut lo),
            Some(&mut hi),
            None,
            None,
            &core::no_array(),
        )
        .unwrap();
        assert_eq!((map.cols(), map.rows(), lo, hi), (33, 33, 1.0, 1.0));
        let grey = image(8, 8, 1, 4);
        let err = c.ncc(&mut Template::new(grey).unwrap(), &mut map);
        assert!(err.is_err(), "a grey template on a colour window");
        let larger = image(9, 8, 3, 4);
        let err = c.ncc(&mut Template::new(larger).unwrap(), &mut map);
        assert!(err.is_err(), "a template of another size than loaded for");
        assert!(
            c.load(&window, Size::new(41, 8)).is_err(),
            "template wider than the window"
        );
    }
}
