//! The rasteriser: textured planar quads warped into their screen ROI only
//! (`warpPerspective` of a precomputed texture), an inverse-depth z-buffer filled per
//! plane with one `addWeighted`, and a person-id buffer for pixel-exact ground truth.
//! All scratch buffers are canvas-sized and reused, so a frame allocates nothing.

use crate::sim::world::camera::{clip_near, Camera};
use nalgebra::{Matrix3, Vector3};
use opencv::core::{self, Mat, Point, Rect, Scalar, Size, Vector, CV_32F, CV_8UC1, CV_8UC3};
use opencv::imgproc::{self, INTER_LINEAR, LINE_8};
use opencv::prelude::*;

/// Fixed-point bits for sub-pixel polygon filling.
const SHIFT: i32 = 4;

/// A textured planar quad: texture column 0..w runs along `right`, row 0..h along `down`.
pub struct Quad<'a> {
    /// Map-frame position of the texture's top-left corner.
    pub tl: Vector3<f64>,
    /// Full width edge vector (m).
    pub right: Vector3<f64>,
    /// Full height edge vector (m).
    pub down: Vector3<f64>,
    /// Texture.
    pub bgr: &'a Mat,
    /// Coverage mask of the texture (255 = opaque); `None` = fully opaque.
    pub mask: Option<&'a Mat>,
    /// Brightness multiplier (lighting) applied to the texture.
    pub gain: f64,
    /// Id written to the id buffer (0 = not a person).
    pub id: u8,
    /// Depth-test against and write the z-buffer (false for the background).
    pub depth: bool,
    /// Restrict drawing to these image rows [first, last) (ground mip bands).
    pub rows: Option<(i32, i32)>,
}

/// Frame-sized buffers of one camera.
pub struct Canvas {
    /// Colour (BGR 8-bit).
    pub bgr: Mat,
    /// Inverse depth (1/m; 0 = infinitely far).
    pub invz: Mat,
    /// Person id + 1 per pixel (0 = no person).
    pub ids: Mat,
    grid_u: Mat,
    grid_v: Mat,
    s_bgr: Mat,
    s_gain: Mat,
    s_mask: Mat,
    s_alpha: Mat,
    s_z: Mat,
    s_cmp: Mat,
}

impl Canvas {
    /// Buffers for a `w`x`h` camera.
    pub fn new(w: i32, h: i32) -> opencv::Result<Canvas> {
        let z3 = || Mat::new_rows_cols_with_default(h, w, CV_8UC3, Scalar::all(0.0));
        let z1 = || Mat::new_rows_cols_with_default(h, w, CV_8UC1, Scalar::all(0.0));
        let zf = || Mat::new_rows_cols_with_default(h, w, CV_32F, Scalar::all(0.0));
        let mut grid_u = zf()?;
        let mut grid_v = zf()?;
        for (i, v) in grid_u.data_typed_mut::<f32>()?.iter_mut().enumerate() {
            *v = (i % w as usize) as f32;
        }
        for (i, v) in grid_v.data_typed_mut::<f32>()?.iter_mut().enumerate() {
            *v = (i / w as usize) as f32;
        }
        Ok(Canvas {
            bgr: z3()?,
            invz: zf()?,
            ids: z1()?,
            grid_u,
            grid_v,
            s_bgr: z3()?,
            s_gain: z3()?,
            s_mask: z1()?,
            s_alpha: z1()?,
            s_z: zf()?,
            s_cmp: z1()?,
        })
    }

    /// Width (px).
    pub fn width(&self) -> i32 {
        self.bgr.cols()
    }

    /// Height (px).
    pub fn height(&self) -> i32 {
        self.bgr.rows()
    }

    /// Clear depth and ids for a new frame (colour is overwritten by the sky).
    pub fn clear(&mut self) -> opencv::Result<()> {
        self.invz.set_to(&Scalar::all(0.0), &core::no_array())?;
        self.ids.set_to(&Scalar::all(0.0), &core::no_array())?;
        Ok(())
    }

    /// Draw `q` as seen by `cam`; returns the ROI touched, if any.
    pub fn draw(&mut self, cam: &Camera, q: &Quad) -> opencv::Result<Option<Rect>> {
        let corners = [q.tl, q.tl + q.right, q.tl + q.right + q.down, q.tl + q.down];
        let cam_pts: Vec<Vector3<f64>> = corners.iter().map(|p| cam.to_cam(p)).collect();
        let clipped = clip_near(&cam_pts);
        if clipped.len() < 3 {
            return Ok(None);
        }
        let proj: Vec<(f64, f64)> = clipped.iter().map(|c| cam.pixel(c)).collect();
        let Some(roi) = self.roi_of(&proj, q.rows) else {
            return Ok(None);
        };
        let (tw, th) = (f64::from(q.bgr.cols()), f64::from(q.bgr.rows()));
        let (ax, ay) = (q.right / tw, q.down / th);
        let origin = q.tl + ax * 0.5 + ay * 0.5;
        let shift = Matrix3::new(
            1.0,
            0.0,
            -f64::from(roi.x),
            0.0,
            1.0,
            -f64::from(roi.y),
            0.0,
            0.0,
            1.0,
        );
        let m = to_mat(&(shift * cam.plane_homography(&origin, &ax, &ay)))?;
        let local = Rect::new(0, 0, roi.width, roi.height);
        let size = Size::new(roi.width, roi.height);
        {
            let mut sb = self.s_bgr.roi_mut(local)?;
            imgproc::warp_perspective(
                q.bgr,
                &mut sb,
                &m,
                size,
                INTER_LINEAR,
                core::BORDER_REPLICATE,
                Scalar::all(0.0),
            )?;
        }
        self.coverage(
            q,
            &m,
            &proj,
            roi,
            clipped.len() != 4 || cam_pts.iter().any(|c| c.z <= 0.0),
        )?;
        if q.depth && !self.depth_test(cam, q, roi)? {
            return Ok(None);
        }
        let mask = self.s_mask.roi(local)?;
        let src = if (q.gain - 1.0).abs() > 1e-6 {
            let sb = self.s_bgr.roi(local)?;
            let mut sg = self.s_gain.roi_mut(local)?;
            sb.convert_to(&mut sg, -1, q.gain, 0.0)?;
            self.s_gain.roi(local)?
        } else {
            self.s_bgr.roi(local)?
        };
        let mut dst = self.bgr.roi_mut(roi)?;
        src.copy_to_masked(&mut dst, &mask)?;
        if q.depth {
            let mut ids = self.ids.roi_mut(roi)?;
            ids.set_to(&Scalar::all(f64::from(q.id)), &mask)?;
        }
        Ok(Some(roi))
    }

    /// Fill `s_mask` over `roi` with the quad's coverage: the warped texture mask and/or
    /// the projected polygon (needed when clipped, where the homography wraps behind).
    fn coverage(
        &mut self,
        q: &Quad,
        m: &Mat,
        proj: &[(f64, f64)],
        roi: Rect,
        clipped: bool,
    ) -> opencv::Result<()> {
        let local = Rect::new(0, 0, roi.width, roi.height);
        let size = Size::new(roi.width, roi.height);
        let mut sm = self.s_mask.roi_mut(local)?;
        if let Some(mask) = q.mask {
            let mut sa = self.s_alpha.roi_mut(local)?;
            imgproc::warp_perspective(
                mask,
                &mut sa,
                m,
                size,
                INTER_LINEAR,
                core::BORDER_CONSTANT,
                Scalar::all(0.0),
            )?;
            imgproc::threshold(&sa, &mut sm, 127.0, 255.0, imgproc::THRESH_BINARY)?;
            if !clipped {
                return Ok(());
            }
            let mut sa = self.s_alpha.roi_mut(local)?;
            fill_local(&mut sa, proj, roi)?;
            let a = self.s_alpha.roi(local)?;
            let mut sm = self.s_mask.roi_mut(local)?;
            let prev = sm.try_clone()?;
            core::bitwise_and(&prev, &a, &mut sm, &core::no_array())?;
            return Ok(());
        }
        fill_local(&mut sm, proj, roi)
    }

    /// Keep only mask pixels nearer than the z-buffer and write their depth; false when the
    /// plane is seen edge-on.
    fn depth_test(&mut self, cam: &Camera, q: &Quad, roi: Rect) -> opencv::Result<bool> {
        let normal = q.right.cross(&q.down);
        let Some((a, b, g)) = cam.plane_inv_depth(&q.tl, &normal) else {
            return Ok(false);
        };
        let local = Rect::new(0, 0, roi.width, roi.height);
        let g = g + a * f64::from(roi.x) + b * f64::from(roi.y);
        {
            let gu = self.grid_u.roi(local)?;
            let gv = self.grid_v.roi(local)?;
            let mut sz = self.s_z.roi_mut(local)?;
            core::add_weighted(&gu, a, &gv, b, g, &mut sz, -1)?;
        }
        let sz = self.s_z.roi(local)?;
        {
            let zb = self.invz.roi(roi)?;
            let mut cmp = self.s_cmp.roi_mut(local)?;
            core::compare(&sz, &zb, &mut cmp, core::CMP_GT)?;
        }
        let cmp = self.s_cmp.roi(local)?;
        let mut sm = self.s_mask.roi_mut(local)?;
        let prev = sm.try_clone()?;
        core::bitwise_and(&prev, &cmp, &mut sm, &core::no_array())?;
        let mut zb = self.invz.roi_mut(roi)?;
        sz.copy_to_masked(&mut zb, &sm)?;
        Ok(true)
    }

    /// Multiply the colour inside a projected map-frame polygon by `factor` (shade,
    /// sun, contact shadows). Only for ground-level polygons drawn before the objects.
    pub fn tint_polygon(
        &mut self,
        cam: &Camera,
        pts: &[Vector3<f64>],
        factor: f64,
    ) -> opencv::Result<()> {
        let cam_pts: Vec<Vector3<f64>> = pts.iter().map(|p| cam.to_cam(p)).collect();
        let clipped = clip_near(&cam_pts);
        if clipped.len() < 3 {
            return Ok(());
        }
        let proj: Vec<(f64, f64)> = clipped.iter().map(|c| cam.pixel(c)).collect();
        let Some(roi) = self.roi_of(&proj, None) else {
            return Ok(());
        };
        let local = Rect::new(0, 0, roi.width, roi.height);
        {
            let mut sm = self.s_mask.roi_mut(local)?;
            fill_local(&mut sm, &proj, roi)?;
        }
        {
            let src = self.bgr.roi(roi)?;
            let mut sg = self.s_gain.roi_mut(local)?;
            src.convert_to(&mut sg, -1, factor, 0.0)?;
        }
        let sg = self.s_gain.roi(local)?;
        let sm = self.s_mask.roi(local)?;
        let mut dst = self.bgr.roi_mut(roi)?;
        sg.copy_to_masked(&mut dst, &sm)
    }

    /// Bounding ROI of projected points, clipped to the canvas (and to `rows`).
    fn roi_of(&self, proj: &[(f64, f64)], rows: Option<(i32, i32)>) -> Option<Rect> {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &(u, v) in proj {
            x0 = x0.min(u);
            y0 = y0.min(v);
            x1 = x1.max(u);
            y1 = y1.max(v);
        }
        let (r0, r1) = rows.unwrap_or((0, self.height()));
        let cl = |v: f64, lo: i32, hi: i32| v.clamp(f64::from(lo), f64::from(hi)) as i32;
        let (ix0, iy0) = (
            cl(x0.floor() - 1.0, 0, self.width()),
            cl(y0.floor() - 1.0, r0, r1),
        );
        let (ix1, iy1) = (
            cl(x1.ceil() + 2.0, 0, self.width()),
            cl(y1.ceil() + 2.0, r0, r1),
        );
        (ix1 > ix0 && iy1 > iy0).then(|| Rect::new(ix0, iy0, ix1 - ix0, iy1 - iy0))
    }
}

/// Zero `dst` (ROI-sized) and fill the polygon `proj` (canvas pixels) in ROI coordinates.
fn fill_local(
    dst: &mut (impl MatTrait + opencv::core::ToInputOutputArray),
    proj: &[(f64, f64)],
    roi: Rect,
) -> opencv::Result<()> {
    dst.set_to(&Scalar::all(0.0), &core::no_array())?;
    let k = f64::from(1 << SHIFT);
    let local: Vec<(f64, f64)> = proj
        .iter()
        .map(|&(u, v)| (u - f64::from(roi.x), v - f64::from(roi.y)))
        .collect();
    // Near-plane clipping can put vertices very far off-screen: clip exactly to a margin.
    let m = 4.0;
    let clipped = clip_rect(
        &local,
        -m,
        -m,
        f64::from(roi.width) + m,
        f64::from(roi.height) + m,
    );
    if clipped.len() < 3 {
        return Ok(());
    }
    let pts: Vector<Point> = clipped
        .iter()
        .map(|&(x, y)| Point::new((x * k).round() as i32, (y * k).round() as i32))
        .collect();
    imgproc::fill_convex_poly(dst, &pts, Scalar::all(255.0), LINE_8, SHIFT)
}

/// Sutherland–Hodgman clip of a 2D polygon to an axis-aligned rectangle.
fn clip_rect(poly: &[(f64, f64)], x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<(f64, f64)> {
    let mut out = poly.to_vec();
    // Each edge: (axis, bound, keep-if-greater).
    for (axis, bound, greater) in [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)] {
        let inside = |p: &(f64, f64)| {
            let c = if axis == 0 { p.0 } else { p.1 };
            if greater {
                c >= bound
            } else {
                c <= bound
            }
        };
        let input = std::mem::take(&mut out);
        for (i, a) in input.iter().enumerate() {
            let b = &input[(i + 1) % input.len()];
            if inside(a) {
                out.push(*a);
            }
            if inside(a) != inside(b) {
                let (ca, cb) = if axis == 0 { (a.0, b.0) } else { (a.1, b.1) };
                let s = (bound - ca) / (cb - ca);
                out.push((a.0 + (b.0 - a.0) * s, a.1 + (b.1 - a.1) * s));
            }
        }
    }
    out
}

/// nalgebra 3x3 → OpenCV 3x3 f64.
fn to_mat(h: &Matrix3<f64>) -> opencv::Result<Mat> {
    let rows: Vec<[f64; 3]> = (0..3).map(|r| [h[(r, 0)], h[(r, 1)], h[(r, 2)]]).collect();
    Mat::from_slice_2d(&rows)
}
