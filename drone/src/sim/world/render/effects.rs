//! Camera realism (issue 4 item 3): global lighting and auto-exposure, motion blur from
//! the drone's rotation, radial lens distortion and sensor noise — all pure functions of
//! the rendered image, the time and the seed, so frames stay deterministic.

use crate::sim::world::pose::CameraMotion;
use crate::sim::world::scenario::{CameraConfig, LightKey};
use crate::sim::world::texture::noise::{mix, Stream};
use opencv::core::{self, Mat, Point, Rect, Scalar, Size, CV_32F, CV_8UC3};
use opencv::imgproc;
use opencv::prelude::*;

/// Extra noise-tile margin (px) so each frame picks a different window.
const NOISE_MARGIN: i32 = 64;
/// Longest motion-blur kernel (px).
const MAX_BLUR_PX: f64 = 31.0;
/// Auto-exposure gain limits (a real sensor's exposure range is finite).
const GAIN_RANGE: (f64, f64) = (0.4, 2.5);

/// Brightness and colour cast at `t` from the lighting keys (linear, held at the ends).
pub fn light_at(keys: &[LightKey], t: f64) -> (f64, [f64; 3]) {
    let Some(first) = keys.first() else {
        return (1.0, [1.0; 3]);
    };
    if t <= first.t_s {
        return (first.brightness, first.cast);
    }
    for w in keys.windows(2) {
        if t <= w[1].t_s {
            let s = (t - w[0].t_s) / (w[1].t_s - w[0].t_s);
            let l = |a: f64, b: f64| a + (b - a) * s;
            let c = [
                l(w[0].cast[0], w[1].cast[0]),
                l(w[0].cast[1], w[1].cast[1]),
                l(w[0].cast[2], w[1].cast[2]),
            ];
            return (l(w[0].brightness, w[1].brightness), c);
        }
    }
    let last = &keys[keys.len() - 1];
    (last.brightness, last.cast)
}

/// Lens model: maps between the pinhole canvas and the distorted output.
#[derive(Debug, Clone, Copy)]
pub struct Lens {
    f: f64,
    k1: f64,
    k2: f64,
    out: (f64, f64),
    canvas: (f64, f64),
}

impl Lens {
    /// Distortion factor 1 + k1 r² + k2 r⁴ at undistorted normalised radius² `r2`.
    fn factor(&self, r2: f64) -> f64 {
        1.0 + self.k1 * r2 + self.k2 * r2 * r2
    }

    /// Undistorted normalised radius for distorted radius `rd` (Newton).
    fn undistort_radius(&self, rd: f64) -> f64 {
        let mut ru = rd;
        for _ in 0..20 {
            let g = ru * self.factor(ru * ru) - rd;
            let dg = 1.0 + 3.0 * self.k1 * ru * ru + 5.0 * self.k2 * ru.powi(4);
            ru -= g / dg;
        }
        ru
    }

    /// Canvas pixel → output pixel.
    pub fn distort(&self, u: f64, v: f64) -> (f64, f64) {
        let (x, y) = ((u - self.canvas.0) / self.f, (v - self.canvas.1) / self.f);
        let k = self.factor(x * x + y * y);
        (self.out.0 + self.f * x * k, self.out.1 + self.f * y * k)
    }

    /// Output pixel → canvas pixel.
    fn undistort(&self, u: f64, v: f64) -> (f64, f64) {
        let (x, y) = ((u - self.out.0) / self.f, (v - self.out.1) / self.f);
        let rd = (x * x + y * y).sqrt();
        let s = if rd < 1e-12 {
            1.0
        } else {
            self.undistort_radius(rd) / rd
        };
        (
            self.canvas.0 + self.f * x * s,
            self.canvas.1 + self.f * y * s,
        )
    }

    /// The lens for an output of `w`x`h`, and the pinhole canvas size it needs.
    pub fn new(cfg: &CameraConfig, w: i32, h: i32) -> (Lens, i32, i32) {
        let out = (f64::from(w) / 2.0 - 0.5, f64::from(h) / 2.0 - 0.5);
        let mut lens = Lens {
            f: cfg.focal_px,
            k1: cfg.k1,
            k2: cfg.k2,
            out,
            canvas: (0.0, 0.0),
        };
        let (cx, cy) = lens.undistort(-0.5, -0.5);
        let (cw, ch) = (
            2 * (cx.abs().ceil() as i32 + 2),
            2 * (cy.abs().ceil() as i32 + 2),
        );
        lens.canvas = (f64::from(cw) / 2.0 - 0.5, f64::from(ch) / 2.0 - 0.5);
        (lens, cw, ch)
    }
}

/// Precomputed noise tiles and distortion maps, plus scratch buffers.
pub struct Effects {
    noise: Mat,
    lens: Option<(Lens, Mat, Mat)>,
}

impl Effects {
    /// Effects for outputs up to `w`x`h`; `lens` when distortion is on.
    pub fn new(
        cfg: &CameraConfig,
        w: i32,
        h: i32,
        lens: Option<Lens>,
        seed: u64,
    ) -> opencv::Result<Effects> {
        let (tw, th) = (w + NOISE_MARGIN, h + NOISE_MARGIN);
        let mut noise = Mat::new_rows_cols_with_default(th, tw, CV_8UC3, Scalar::all(128.0))?;
        let mut rng = Stream::new(seed ^ 0x0015_E5EE_D000);
        for p in noise.data_bytes_mut()?.iter_mut() {
            // Box–Muller normal deviate.
            let (u1, u2) = (rng.next_f64().max(1e-12), rng.next_f64());
            let z = (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos() * cfg.noise_sigma;
            *p = (128.0 + z.round()).clamp(0.0, 255.0) as u8;
        }
        let lens = match lens {
            Some(l) => Some((l, maps(&l, w, h, true)?, maps(&l, w, h, false)?)),
            None => None,
        };
        Ok(Effects { noise, lens })
    }

    /// The lens, when distortion is on.
    pub fn lens(&self) -> Option<&Lens> {
        self.lens.as_ref().map(|l| &l.0)
    }

    /// Global lighting × auto-exposure (`src` → `dst`). Exposure meters the lit frame
    /// (pure per frame) and compensates `auto_exposure` of the deviation from the target.
    pub fn expose(
        &self,
        src: &Mat,
        dst: &mut Mat,
        light: (f64, [f64; 3]),
        cfg: &CameraConfig,
    ) -> opencv::Result<()> {
        let (b, cast) = light;
        let k = [b * cast[2], b * cast[1], b * cast[0]]; // BGR
        let m = core::mean(src, &core::no_array())?;
        let luma = 0.114 * m[0] * k[0] + 0.587 * m[1] * k[1] + 0.299 * m[2] * k[2];
        let gain = if cfg.auto_exposure > 0.0 && luma > 1.0 {
            (cfg.exposure_target / luma)
                .powf(cfg.auto_exposure)
                .clamp(GAIN_RANGE.0, GAIN_RANGE.1)
        } else {
            1.0
        };
        let s = Scalar::new(k[0] * gain, k[1] * gain, k[2] * gain, 0.0);
        core::multiply(src, &s, dst, 1.0, -1)
    }

    /// Box blur along the image motion caused by the drone's rotation during the exposure
    /// (`src` → `dst`); false (nothing written) when the blur would be under 2 px.
    pub fn motion_blur(
        &self,
        src: &Mat,
        dst: &mut Mat,
        motion: &CameraMotion,
        cfg: &CameraConfig,
        f: f64,
    ) -> opencv::Result<bool> {
        let e = cfg.exposure_ms / 1000.0;
        let (w, h) = (f64::from(src.cols()), f64::from(src.rows()));
        let rad = |d: f64| d.abs().to_radians() * e;
        let lx = (rad(motion.yaw_rate_dps) * f + rad(motion.roll_rate_dps) * h / 2.0)
            .min(MAX_BLUR_PX)
            .round();
        let ly = (rad(motion.pitch_rate_dps) * f + rad(motion.roll_rate_dps) * w / 4.0)
            .min(MAX_BLUR_PX)
            .round();
        if lx < 2.0 && ly < 2.0 {
            return Ok(false);
        }
        let k = Size::new(lx.max(1.0) as i32, ly.max(1.0) as i32);
        imgproc::blur(src, dst, k, Point::new(-1, -1), core::BORDER_REPLICATE)?;
        Ok(true)
    }

    /// Lens distortion from the pinhole canvas to the output (colour bilinear, ids
    /// nearest), or a plain copy when off.
    pub fn project(
        &self,
        bgr: &Mat,
        ids: &Mat,
        out: &mut Mat,
        ids_out: &mut Mat,
    ) -> opencv::Result<()> {
        match &self.lens {
            Some((_, mx, my)) => {
                imgproc::remap(
                    bgr,
                    out,
                    mx,
                    my,
                    imgproc::INTER_LINEAR,
                    core::BORDER_CONSTANT,
                    Scalar::all(0.0),
                )?;
                imgproc::remap(
                    ids,
                    ids_out,
                    mx,
                    my,
                    imgproc::INTER_NEAREST,
                    core::BORDER_CONSTANT,
                    Scalar::all(0.0),
                )
            }
            None => {
                bgr.copy_to(out)?;
                ids.copy_to(ids_out)
            }
        }
    }

    /// Add sensor noise (`src` → `out`): a window of the precomputed tile chosen by
    /// (seed, t), stored biased by 128 so one saturating `addWeighted` applies it.
    pub fn noise(
        &self,
        src: &Mat,
        out: &mut Mat,
        t: f64,
        seed: u64,
        cfg: &CameraConfig,
    ) -> opencv::Result<()> {
        if cfg.noise_sigma <= 0.0 {
            return src.copy_to(out);
        }
        let h = mix(seed ^ mix((t * 1e6).round() as i64 as u64));
        let (ox, oy) = (
            (h % NOISE_MARGIN as u64) as i32,
            ((h >> 20) % NOISE_MARGIN as u64) as i32,
        );
        let r = Rect::new(ox, oy, src.cols(), src.rows());
        core::add_weighted(src, 1.0, &self.noise.roi(r)?, 1.0, -128.0, out, -1)
    }
}

/// Remap tables (x and y) from output pixels to canvas pixels.
fn maps(l: &Lens, w: i32, h: i32, x: bool) -> opencv::Result<Mat> {
    let mut m = Mat::new_rows_cols_with_default(h, w, CV_32F, Scalar::all(0.0))?;
    for (i, v) in m.data_typed_mut::<f32>()?.iter_mut().enumerate() {
        let (u, vv) = l.undistort(f64::from(i as i32 % w), f64::from(i as i32 / w));
        *v = if x { u } else { vv } as f32;
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lens_round_trips_and_needs_a_wider_canvas() {
        let cfg = CameraConfig {
            distortion: true,
            ..CameraConfig::default()
        };
        let (l, cw, ch) = Lens::new(&cfg, 640, 360);
        assert!(cw > 640 && ch > 360, "{cw}x{ch}");
        let (u, v) = l.undistort(10.0, 20.0);
        let (a, b) = l.distort(u, v);
        assert!((a - 10.0).abs() < 1e-6 && (b - 20.0).abs() < 1e-6);
    }

    #[test]
    fn light_keys_interpolate() {
        let keys = [
            LightKey {
                t_s: 0.0,
                brightness: 1.0,
                cast: [1.0, 1.0, 1.0],
            },
            LightKey {
                t_s: 10.0,
                brightness: 0.5,
                cast: [1.0, 0.8, 0.6],
            },
        ];
        let (b, c) = light_at(&keys, 5.0);
        assert!((b - 0.75).abs() < 1e-12 && (c[2] - 0.8).abs() < 1e-12);
        assert_eq!(light_at(&keys, 99.0).0, 0.5);
    }
}
