//! The renderer: `World` turns (scenario, seed, time, pose) into the
//! front camera's 640x360 frame, the bottom camera's 320x240 ground view and the frame's
//! ground truth. Pure: the same inputs give byte-identical pixels; `&mut self` is only for
//! the reusable buffers.
//!
//! Frame pipeline: sky → backdrops → ground (mip band per distance) → sun/shade regions
//! and contact shadows → z-buffered occluder faces, calibration decal and people →
//! lighting × auto-exposure → rotation blur → lens distortion → sensor noise.

mod effects;
mod raster;
mod scene;

pub use effects::light_at;

use super::camera::{Camera, Mount};
use super::error::WorldError;
use super::placement::PlacedPerson;
use super::pose::{CameraMotion, CameraPose};
use super::scenario::{Role, Scenario};
use super::sprite::Sprite;
use super::texture::{backdrop, bgr_scalar, lerp};
use super::truth::{bounds, id_stats, polygon_area, FrameTruth, IdStats, PersonTruth};
use super::walk::Walk;
use effects::{Effects, Lens};
use nalgebra::Vector3;
use opencv::core::{Mat, Rect, Scalar, CV_8UC1};
use opencv::prelude::*;
use raster::Canvas;
use scene::{Face, Ground, Person};
use std::path::Path;

/// Front camera frame size (drone.md §3).
pub const FRONT_SIZE: (i32, i32) = (640, 360);
/// Bottom camera frame size (drone.md §3).
pub const BOTTOM_SIZE: (i32, i32) = (320, 240);
/// Contact shadow: (radius across, radius along, darkening) of the outer and inner
/// ellipse under each person (m): a soft two-step penumbra.
const SHADOWS: [(f64, f64, f64); 2] = [(0.42, 0.3, 0.85), (0.28, 0.2, 0.8)];

/// Buffers of one camera: the pinhole canvas and the output-sized id buffer.
struct Buffers {
    canvas: Canvas,
    ids: Mat,
    tmp: Mat,
}

/// The last front render's id statistics, reused by [`World::truth`].
struct Last {
    t: f64,
    pose: CameraPose,
    stats: Vec<IdStats>,
}

/// A world ready to render.
pub struct World {
    scenario: Scenario,
    people: Vec<Person>,
    faces: Vec<Face>,
    backdrops: Vec<Face>,
    ground: Ground,
    front: Option<Buffers>,
    bottom: Option<Buffers>,
    front_fx: Effects,
    bottom_fx: Effects,
    canvas_size: (i32, i32),
    last: Option<Last>,
    /// The scenario's own target, made a distractor while a placed person is the target.
    demoted: Option<usize>,
}

impl World {
    /// Build textures and geometry for `scenario`; people with a photo id are looked up in
    /// `persons_dir` (laid out like `shared/data/persons/ccp`), else generated.
    pub fn new(scenario: &Scenario, persons_dir: Option<&Path>) -> Result<World, WorldError> {
        scenario.validate()?;
        let cfg = &scenario.camera;
        let lens = cfg
            .distortion
            .then(|| Lens::new(cfg, FRONT_SIZE.0, FRONT_SIZE.1));
        let canvas_size = lens.map_or(FRONT_SIZE, |(_, w, h)| (w, h));
        let (decal, wall) = scene::calibration(scenario)?;
        let sun = scenario.lighting.sun_azimuth_deg;
        let mut faces = Vec::new();
        for (i, o) in scenario.occluders.iter().chain(wall.iter()).enumerate() {
            faces.extend(scene::occluder_faces(
                o,
                sun,
                scenario.seed.wrapping_add(1000 + 10 * i as u64),
            )?);
        }
        faces.extend(decal);
        Ok(World {
            people: scene::people(scenario, persons_dir)?,
            faces,
            backdrops: scene::backdrops(scenario)?,
            ground: scene::ground_model(scenario)?,
            front: Some(buffers(canvas_size, FRONT_SIZE)?),
            bottom: Some(buffers(BOTTOM_SIZE, BOTTOM_SIZE)?),
            front_fx: Effects::new(
                cfg,
                FRONT_SIZE.0,
                FRONT_SIZE.1,
                lens.map(|l| l.0),
                scenario.seed,
            )?,
            bottom_fx: Effects::new(
                cfg,
                BOTTOM_SIZE.0,
                BOTTOM_SIZE.1,
                None,
                scenario.seed.wrapping_add(1),
            )?,
            canvas_size,
            scenario: scenario.clone(),
            last: None,
            demoted: None,
        })
    }

    /// The scenario this world renders.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Replace the people placed before (if any) by `people`. When one of them is
    /// the target, the scenario's own target walks on as a distractor. Every sprite is built
    /// and every path checked before anything changes: an error leaves the world as it was.
    pub fn place(&mut self, people: Vec<PlacedPerson>) -> Result<(), WorldError> {
        let mut next = self.scenario.clone();
        let keep: Vec<bool> = self.people.iter().map(|p| !p.placed).collect();
        let mut i = 0;
        next.people.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        let own_target = self.demoted.or_else(|| next.target_index());
        let places_target = people.iter().any(|p| p.spec.role == Role::Target);
        if let (Some(t), true) = (own_target, places_target) {
            next.people[t].role = Role::Distractor;
        }
        if let (Some(t), false) = (self.demoted, places_target) {
            next.people[t].role = Role::Target;
        }
        next.people.extend(people.iter().map(|p| p.spec.clone()));
        next.validate()?;
        let mut added = Vec::with_capacity(people.len());
        for p in people {
            added.push(Person {
                sprite: Sprite::from_cutout(&p.bgr, &p.mask, p.photo)?,
                walk: Walk::new(&p.spec),
                spec: p.spec,
                placed: true,
            });
        }
        self.people.retain(|p| !p.placed);
        for (p, spec) in self.people.iter_mut().zip(&next.people) {
            p.spec.role = spec.role;
        }
        self.demoted = if places_target { own_target } else { None };
        self.people.extend(added);
        self.scenario = next;
        self.last = None;
        Ok(())
    }

    /// Remove every placed person; the scenario's own target is the target again.
    pub fn clear_placed(&mut self) -> Result<(), WorldError> {
        self.place(Vec::new())
    }

    /// Names of the people placed at run time, in world order.
    pub fn placed_names(&self) -> Vec<String> {
        self.people
            .iter()
            .filter(|p| p.placed)
            .map(|p| p.spec.name.clone())
            .collect()
    }

    /// The photo person `index` was made from (what a user uploads as the target photo).
    pub fn person_photo(&self, index: usize) -> Option<&Mat> {
        self.people.get(index).map(|p| &p.sprite.photo)
    }

    /// Feet position (north, east) of the target at `t`, when present.
    pub fn target_position(&self, t: f64) -> Option<(f64, f64)> {
        let i = self.scenario.target_index()?;
        self.people[i].walk.at(t).map(|s| (s.x, s.y))
    }

    /// Mask (255 = visible pixel) of person `index` in the last front render.
    pub fn person_mask(&self, index: usize) -> Result<Mat, WorldError> {
        let mut m = Mat::default();
        let Some(buf) = &self.front else {
            return Ok(m);
        };
        opencv::core::compare(
            &buf.ids,
            &Scalar::all((index + 1) as f64),
            &mut m,
            opencv::core::CMP_EQ,
        )?;
        Ok(m)
    }

    /// Render the front camera (640x360 BGR) of a still camera.
    pub fn render_front(
        &mut self,
        t: f64,
        pose: &CameraPose,
        out: &mut Mat,
    ) -> Result<(), WorldError> {
        self.render_front_moving(t, pose, &CameraMotion::default(), out)
    }

    /// Render the front camera with rotation blur from `motion`.
    pub fn render_front_moving(
        &mut self,
        t: f64,
        pose: &CameraPose,
        motion: &CameraMotion,
        out: &mut Mat,
    ) -> Result<(), WorldError> {
        let mut buf = self
            .front
            .take()
            .map_or_else(|| buffers(self.canvas_size, FRONT_SIZE), Ok)?;
        let result = self.compose_front(&mut buf, t, pose, motion, out);
        let stats = result.and_then(|_| Ok(id_stats(&buf.ids, self.people.len())?));
        self.front = Some(buf);
        self.last = Some(Last {
            t,
            pose: *pose,
            stats: stats?,
        });
        Ok(())
    }

    /// Render the bottom camera (320x240 BGR): the ground under the drone.
    pub fn render_bottom(
        &mut self,
        t: f64,
        pose: &CameraPose,
        out: &mut Mat,
    ) -> Result<(), WorldError> {
        let mut buf = self
            .bottom
            .take()
            .map_or_else(|| buffers(BOTTOM_SIZE, BOTTOM_SIZE), Ok)?;
        let cam = Camera::new(
            Mount::Bottom,
            pose,
            self.scenario.camera.bottom_focal_px,
            BOTTOM_SIZE.0,
            BOTTOM_SIZE.1,
        );
        let result = self.compose_ground(&mut buf.canvas, &cam, t).and_then(|_| {
            let (cfg, fx) = (&self.scenario.camera, &self.bottom_fx);
            fx.expose(
                &buf.canvas.bgr,
                &mut buf.tmp,
                light_at(&self.scenario.lighting.keys, t),
                cfg,
            )?;
            fx.noise(&buf.tmp, out, t, self.scenario.seed, cfg)?;
            Ok(())
        });
        self.bottom = Some(buf);
        result
    }

    /// Ground truth of the front frame at (t, pose). Uses the id buffer of the last
    /// `render_front` when it was for the same inputs, else renders one privately.
    pub fn truth(&self, t: f64, pose: &CameraPose) -> FrameTruth {
        let stats = match &self.last {
            Some(l) if l.t == t && l.pose == *pose => Some(l.stats.clone()),
            _ => self
                .private_stats(t, pose)
                .map_err(|e| tracing::warn!("truth render failed: {e}"))
                .ok(),
        };
        self.truth_from(t, pose, stats.as_deref())
    }

    fn private_stats(&self, t: f64, pose: &CameraPose) -> Result<Vec<IdStats>, WorldError> {
        let mut buf = buffers(self.canvas_size, FRONT_SIZE)?;
        let mut out = Mat::default();
        self.compose_front(&mut buf, t, pose, &CameraMotion::default(), &mut out)?;
        Ok(id_stats(&buf.ids, self.people.len())?)
    }

    fn front_camera(&self, pose: &CameraPose) -> Camera {
        Camera::new(
            Mount::Front,
            pose,
            self.scenario.camera.focal_px,
            self.canvas_size.0,
            self.canvas_size.1,
        )
    }

    fn compose_front(
        &self,
        buf: &mut Buffers,
        t: f64,
        pose: &CameraPose,
        motion: &CameraMotion,
        out: &mut Mat,
    ) -> Result<(), WorldError> {
        let cam = self.front_camera(pose);
        let cv = &mut buf.canvas;
        self.compose_ground(cv, &cam, t)?;
        for face in self.faces.iter().filter(|f| f.faces(&cam.centre)) {
            cv.draw(&cam, &face.quad(true, &cam))?;
        }
        let walking = self.scenario.camera.walking_motion;
        for (i, p) in self.people.iter().enumerate() {
            let Some(pl) = p.place(t, &cam.centre, walking) else {
                continue;
            };
            let level = p
                .sprite
                .level_for(projected_height(&cam, &pl.feet, p.spec.height_m));
            let quad = raster::Quad {
                tl: pl.tl,
                right: pl.right,
                down: pl.down,
                bgr: &level.bgr,
                mask: Some(&level.mask),
                gain: scene::light_factor(&self.scenario.lighting.regions, pl.feet.x, pl.feet.y),
                id: (i + 1) as u8,
                depth: true,
                rows: None,
            };
            cv.draw(&cam, &quad)?;
        }
        let (cfg, fx) = (&self.scenario.camera, &self.front_fx);
        fx.expose(
            &cv.bgr,
            &mut buf.tmp,
            light_at(&self.scenario.lighting.keys, t),
            cfg,
        )?;
        std::mem::swap(&mut cv.bgr, &mut buf.tmp);
        if fx.motion_blur(&cv.bgr, &mut buf.tmp, motion, cfg, cam.f)? {
            std::mem::swap(&mut cv.bgr, &mut buf.tmp);
        }
        fx.project(&cv.bgr, &cv.ids, &mut buf.tmp, &mut buf.ids)?;
        fx.noise(&buf.tmp, out, t, self.scenario.seed, cfg)?;
        Ok(())
    }

    /// Sky, backdrops, ground, light regions and contact shadows (no depth).
    fn compose_ground(&self, cv: &mut Canvas, cam: &Camera, t: f64) -> Result<(), WorldError> {
        cv.clear()?;
        let ground_plane = cam.plane_inv_depth(&Vector3::zeros(), &scene::up());
        self.sky(cv, cam, ground_plane)?;
        for b in self.backdrops.iter().filter(|b| b.faces(&cam.centre)) {
            cv.draw(cam, &b.quad(false, cam))?;
        }
        if let Some(plane) = ground_plane {
            for (level, rows) in ground_bands(cam, plane, &self.ground) {
                cv.draw(cam, &self.ground.quad(level, rows))?;
            }
        }
        for r in &self.scenario.lighting.regions {
            cv.tint_polygon(cam, &scene::region_polygon(r), r.factor)?;
        }
        for p in &self.people {
            let Some(s) = p.walk.at(t) else { continue };
            for (ra, rb, k) in SHADOWS {
                let pts: Vec<Vector3<f64>> = (0..16)
                    .map(|i| {
                        let a = f64::from(i) * std::f64::consts::TAU / 16.0;
                        Vector3::new(s.x + rb * a.cos(), s.y + ra * a.sin(), 0.0)
                    })
                    .collect();
                cv.tint_polygon(cam, &pts, k)?;
            }
        }
        Ok(())
    }

    /// Vertical sky gradient relative to the horizon row at the image centre.
    fn sky(
        &self,
        cv: &mut Canvas,
        cam: &Camera,
        plane: Option<(f64, f64, f64)>,
    ) -> Result<(), WorldError> {
        let (zenith, horizon) = backdrop::sky(self.scenario.world.backdrop);
        let h = cv.height();
        let v_h = match plane {
            Some((a, b, g)) if b.abs() > 1e-12 => -(a * cam.cx + g) / b,
            _ => f64::from(h) / 2.0,
        };
        let w = cv.width();
        for row in 0..h {
            let s = ((v_h - f64::from(row)) / f64::from(h)).clamp(0.0, 1.0);
            let c = bgr_scalar(lerp(horizon, zenith, s));
            cv.bgr
                .roi_mut(Rect::new(0, row, w, 1))?
                .set_to(&c, &opencv::core::no_array())?;
        }
        Ok(())
    }

    fn truth_from(&self, t: f64, pose: &CameraPose, stats: Option<&[IdStats]>) -> FrameTruth {
        let cam = self.front_camera(pose);
        let lens = self.front_fx.lens();
        let to_out = |(u, v): (f64, f64)| lens.map_or((u, v), |l| l.distort(u, v));
        let people = self
            .people
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let st = stats.and_then(|s| s.get(i)).copied();
                let pl = p.place(t, &cam.centre, self.scenario.camera.walking_motion);
                let mut pt = PersonTruth {
                    index: i,
                    name: p.spec.name.clone(),
                    role: p.spec.role,
                    present: pl.is_some(),
                    position_m: [0.0; 3],
                    heading_deg: 0.0,
                    speed_mps: 0.0,
                    height_m: p.spec.height_m,
                    distance_m: 0.0,
                    depth_m: None,
                    visible_px: st.map_or(0, |s| s.count),
                    visible_fraction: 0.0,
                    visible_box: st.and_then(|s| s.rect()),
                    full_box: None,
                    upper_box: None,
                };
                let Some(pl) = pl else { return pt };
                pt.position_m = [pl.state.x, pl.state.y, 0.0];
                pt.heading_deg = pl.state.heading_deg;
                pt.speed_mps = pl.state.speed_mps;
                pt.distance_m =
                    ((pl.state.x - pose.x).powi(2) + (pl.state.y - pose.y).powi(2)).sqrt();
                let chest = pl.feet + scene::up() * (0.691 * p.spec.height_m);
                let cz = cam.to_cam(&chest).z;
                pt.depth_m = (cz > 0.0).then_some(cz);
                let outline = |fx0: f64, fx1: f64, fy0: f64, fy1: f64| -> Option<Vec<(f64, f64)>> {
                    edge_samples(fx0, fx1, fy0, fy1)
                        .into_iter()
                        .map(|(a, b)| {
                            cam.project(&(pl.tl + pl.right * a + pl.down * b))
                                .map(to_out)
                        })
                        .collect()
                };
                if let Some(full) = outline(0.0, 1.0, 0.0, 1.0) {
                    pt.full_box = bounds(&full).map(|b| [b[0] + 0.5, b[1] + 0.5, b[2], b[3]]);
                    let area = polygon_area(&full) * p.sprite.fill;
                    if area > 0.0 {
                        pt.visible_fraction = (f64::from(pt.visible_px) / area).min(1.0);
                    }
                }
                let (top, bottom) = super::body::upper_band_from_top();
                let (ux0, ux1) = p.sprite.upper_x;
                pt.upper_box = outline(ux0, ux1, top, bottom)
                    .and_then(|pts| bounds(&pts))
                    .map(|b| [b[0] + 0.5, b[1] + 0.5, b[2], b[3]]);
                pt
            })
            .collect();
        FrameTruth {
            t_s: t,
            width: FRONT_SIZE.0,
            height: FRONT_SIZE.1,
            drone: *pose,
            people,
        }
    }
}

fn buffers(canvas: (i32, i32), out: (i32, i32)) -> Result<Buffers, WorldError> {
    Ok(Buffers {
        canvas: Canvas::new(canvas.0, canvas.1)?,
        ids: Mat::new_rows_cols_with_default(out.1, out.0, CV_8UC1, Scalar::all(0.0))?,
        tmp: Mat::default(),
    })
}

/// Approximate on-screen height (px) of a person `h` tall standing at `feet`.
fn projected_height(cam: &Camera, feet: &Vector3<f64>, h: f64) -> f64 {
    let z = cam.to_cam(&(feet + scene::up() * (h / 2.0))).z;
    if z <= 0.0 {
        return 0.0;
    }
    cam.f * h / z
}

/// Points along the edges of the billboard sub-rectangle [fx0, fx1] × [fy0, fy1]
/// (fractions of width and height), for boxes that stay right under distortion.
fn edge_samples(fx0: f64, fx1: f64, fy0: f64, fy1: f64) -> Vec<(f64, f64)> {
    const N: usize = 6;
    let mut pts = Vec::with_capacity(4 * N);
    for i in 0..N {
        let s = i as f64 / N as f64;
        pts.push((fx0 + (fx1 - fx0) * s, fy0));
        pts.push((fx1, fy0 + (fy1 - fy0) * s));
        pts.push((fx1 - (fx1 - fx0) * s, fy1));
        pts.push((fx0, fy1 - (fy1 - fy0) * s));
    }
    // Polygon order for the area: top edge, right edge, bottom edge, left edge.
    let mut ordered = Vec::with_capacity(pts.len());
    for k in 0..4 {
        ordered.extend(pts.iter().skip(k).step_by(4));
    }
    ordered
}

/// Image row bands of the ground with the mip level that keeps texels ≈ pixel size: level
/// L where the depth along the centre column lies in [f·texel·2^L, f·texel·2^(L+1)).
fn ground_bands(
    cam: &Camera,
    (a, b, g): (f64, f64, f64),
    ground: &Ground,
) -> Vec<(usize, (i32, i32))> {
    let max_level = ground.levels.len() - 1;
    // The nearest ground point of each row (an end of the row when the camera rolls).
    let reach = (a * f64::from(cam.width - 1)).max(0.0);
    let level_of = |row: i32| -> Option<usize> {
        let inv = reach + b * f64::from(row) + g;
        if inv <= 0.0 {
            return None;
        }
        let ratio = (1.0 / inv) / (cam.f * ground.texel_m);
        Some(if ratio < 2.0 {
            0
        } else {
            (ratio.log2().floor() as usize).min(max_level)
        })
    };
    let mut bands: Vec<(usize, (i32, i32))> = Vec::new();
    for row in 0..cam.height {
        let Some(l) = level_of(row) else { continue };
        match bands.last_mut() {
            Some((lv, (_, end))) if *lv == l && *end == row => *end = row + 1,
            _ => bands.push((l, (row, row + 1))),
        }
    }
    bands
}
