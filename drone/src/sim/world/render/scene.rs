//! The world's geometry and textures, built once from the scenario: ground, backdrops,
//! occluder faces, the calibration decal and the people.

use super::raster::Quad;
use crate::sim::world::camera::Camera;
use crate::sim::world::cutout::sprite_from_photo_file;
use crate::sim::world::error::WorldError;
use crate::sim::world::scenario::{
    LightRegion, Material, OccluderKind, OccluderSpec, PersonSpec, Scenario,
};
use crate::sim::world::sprite::Sprite;
use crate::sim::world::texture::{backdrop, ground, material, people, template};
use crate::sim::world::walk::{Walk, WalkState};
use nalgebra::Vector3;
use opencv::core::{Mat, Size};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::Path;

/// Up in the map frame.
pub fn up() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, 1.0)
}

/// Horizontal unit vector at heading `deg` (clockwise from north).
pub fn heading(deg: f64) -> Vector3<f64> {
    let (s, c) = deg.to_radians().sin_cos();
    Vector3::new(c, s, 0.0)
}

/// Right-hand direction of a viewer looking along horizontal `v`: heading + 90°.
pub fn right_of(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-v.y, v.x, 0.0)
}

/// A textured vertical or horizontal face.
pub struct Face {
    /// Top-left corner (as seen from outside).
    pub tl: Vector3<f64>,
    /// Width edge.
    pub right: Vector3<f64>,
    /// Height edge.
    pub down: Vector3<f64>,
    /// Outward normal.
    pub normal: Vector3<f64>,
    /// A point on the face (its centre).
    pub centre: Vector3<f64>,
    /// Texture mip chain (level 0 = finest).
    pub tex: Vec<Mat>,
    /// Coverage mip chain (backdrops: the skyline).
    pub mask: Option<Vec<Mat>>,
    /// Fixed shading (sun on the face).
    pub gain: f64,
}

/// Halve `m` (area filter) until its short side would drop under 8 px.
pub fn mip_chain(m: Mat) -> Result<Vec<Mat>, WorldError> {
    let mut levels = vec![m];
    loop {
        let prev = &levels[levels.len() - 1];
        if prev.cols().min(prev.rows()) < 16 {
            return Ok(levels);
        }
        let mut next = Mat::default();
        let size = Size::new((prev.cols() + 1) / 2, (prev.rows() + 1) / 2);
        imgproc::resize(prev, &mut next, size, 0.0, 0.0, imgproc::INTER_AREA)?;
        levels.push(next);
    }
}

impl Face {
    /// A vertical face standing on `base` (bottom centre), `width` wide and `height` high,
    /// facing horizontal `normal`.
    fn vertical(
        base: Vector3<f64>,
        normal: Vector3<f64>,
        width: f64,
        height: f64,
        tex: Mat,
        gain: f64,
    ) -> Result<Face, WorldError> {
        let r = right_of(&-normal);
        Ok(Face {
            tl: base - r * (width / 2.0) + up() * height,
            right: r * width,
            down: -up() * height,
            normal,
            centre: base + up() * (height / 2.0),
            tex: mip_chain(tex)?,
            mask: None,
            gain,
        })
    }

    /// The face as a quad to rasterise for `cam`, with the mip level whose texels are about
    /// one pixel at the face centre (texels per pixel = (z / f) / texel size).
    pub fn quad(&self, depth: bool, cam: &Camera) -> Quad<'_> {
        let z = cam.to_cam(&self.centre).z;
        let texel = self.right.norm() / f64::from(self.tex[0].cols());
        let level = if z > 0.0 {
            ((z / cam.f / texel).log2().round().max(0.0) as usize).min(self.tex.len() - 1)
        } else {
            0
        };
        Quad {
            tl: self.tl,
            right: self.right,
            down: self.down,
            bgr: &self.tex[level],
            mask: self.mask.as_ref().map(|m| &m[level.min(m.len() - 1)]),
            gain: self.gain,
            id: 0,
            depth,
            rows: None,
        }
    }

    /// Seen from the front by a camera at `c`.
    pub fn faces(&self, c: &Vector3<f64>) -> bool {
        (c - self.centre).dot(&self.normal) > 0.0
    }
}

/// The ground: a mip chain over the world rectangle.
pub struct Ground {
    /// Level 0 = finest; each next level halves the resolution.
    pub levels: Vec<Mat>,
    /// Metres per level-0 texel.
    pub texel_m: f64,
    /// North-west corner.
    pub tl: Vector3<f64>,
}

impl Ground {
    /// Quad of mip `level` restricted to `rows`.
    pub fn quad(&self, level: usize, rows: (i32, i32)) -> Quad<'_> {
        let l = &self.levels[level];
        let k = self.texel_m * f64::from(self.levels[0].cols()) / f64::from(l.cols());
        Quad {
            tl: self.tl,
            right: Vector3::new(0.0, k * f64::from(l.cols()), 0.0),
            down: Vector3::new(-k * f64::from(l.rows()), 0.0, 0.0),
            bgr: l,
            mask: None,
            gain: 1.0,
            id: 0,
            depth: false,
            rows: Some(rows),
        }
    }
}

/// One person: look, path and size.
pub struct Person {
    /// The scenario entry.
    pub spec: PersonSpec,
    /// Appearance.
    pub sprite: Sprite,
    /// Timeline.
    pub walk: Walk,
    /// Placed at run time from a photo ([`crate::sim::world::placement`]), not by the scenario.
    pub placed: bool,
}

/// Where a person's billboard is at one instant.
pub struct Placement {
    /// Kinematics.
    pub state: WalkState,
    /// Feet centre (with the walking bob).
    pub feet: Vector3<f64>,
    /// Top-left corner of the billboard.
    pub tl: Vector3<f64>,
    /// Width edge (camera-facing, horizontal).
    pub right: Vector3<f64>,
    /// Height edge (straight down).
    pub down: Vector3<f64>,
}

/// Gait constants for the light walking motion: step length (m), vertical bob (m) and
/// stride sway of the silhouette width (share). Typical adult walking figures.
const STEP_M: f64 = 0.7;
const BOB_M: f64 = 0.02;
const SWAY: f64 = 0.04;

impl Person {
    /// Billboard at time `t`, facing a camera at `cam` (horizontally), or `None` when absent.
    pub fn place(&self, t: f64, cam: &Vector3<f64>, walking_motion: bool) -> Option<Placement> {
        let state = self.walk.at(t)?;
        let phase = state.walked_m / STEP_M * std::f64::consts::TAU;
        let moving = walking_motion && state.speed_mps > 0.0;
        let (bob, sway) = if moving {
            (
                BOB_M * 0.5 * (1.0 - phase.cos()),
                1.0 + SWAY * (phase / 2.0).sin().abs(),
            )
        } else {
            (0.0, 1.0)
        };
        let feet = Vector3::new(state.x, state.y, bob);
        let mut view = Vector3::new(feet.x - cam.x, feet.y - cam.y, 0.0);
        if view.norm() < 1e-6 {
            view = heading(state.heading_deg);
        }
        let r = right_of(&view.normalize());
        let (h, w) = (
            self.spec.height_m,
            self.spec.height_m * self.sprite.aspect * sway,
        );
        Some(Placement {
            state,
            feet,
            tl: feet - r * (w / 2.0) + up() * h,
            right: r * w,
            down: -up() * h,
        })
    }
}

/// An occluder's five faces.
pub fn occluder_faces(o: &OccluderSpec, sun_deg: f64, seed: u64) -> Result<Vec<Face>, WorldError> {
    let [w, d, h] = o.size_m;
    let f = heading(o.yaw_deg);
    let r = right_of(&f);
    let c = Vector3::new(o.x, o.y, 0.0);
    let sun = heading(sun_deg);
    let mat = o.material();
    let shade = |n: &Vector3<f64>| 0.7 + 0.35 * n.dot(&sun).max(0.0);
    let mut faces = Vec::with_capacity(5);
    for (i, (n, half, width)) in [
        (f, d / 2.0, w),
        (-f, d / 2.0, w),
        (r, w / 2.0, d),
        (-r, w / 2.0, d),
    ]
    .into_iter()
    .enumerate()
    {
        let tex = material::face(mat, width, h, seed.wrapping_add(i as u64))?;
        faces.push(Face::vertical(c + n * half, n, width, h, tex, shade(&n))?);
    }
    let top_mat = if o.kind == OccluderKind::Box {
        mat
    } else {
        Material::Concrete
    };
    faces.push(Face {
        tl: c + f * (d / 2.0) - r * (w / 2.0) + up() * h,
        right: r * w,
        down: -f * d,
        normal: up(),
        centre: c + up() * h,
        tex: mip_chain(material::face(top_mat, w, d, seed.wrapping_add(9))?)?,
        mask: None,
        gain: 1.05,
    });
    Ok(faces)
}

/// The calibration template decal and its wall (drone.md §4.2).
pub fn calibration(s: &Scenario) -> Result<(Option<Face>, Option<OccluderSpec>), WorldError> {
    let Some(c) = &s.calibration else {
        return Ok((None, None));
    };
    let n = heading(c.facing_deg);
    let base = Vector3::new(c.x, c.y, c.z - template::SHEET_H_M / 2.0);
    let decal = Face::vertical(
        base,
        n,
        template::SHEET_W_M,
        template::SHEET_H_M,
        template::template()?,
        1.0,
    )?;
    // The wall's front face sits 2 mm behind the sheet (no z-fighting).
    let thick = 0.1;
    let wall = c.wall.then(|| OccluderSpec {
        kind: OccluderKind::Wall,
        x: c.x - n.x * (thick / 2.0 + 0.002),
        y: c.y - n.y * (thick / 2.0 + 0.002),
        size_m: [3.0, thick, 2.5_f64.max(c.z + 0.6)],
        yaw_deg: c.facing_deg,
        material: Some(Material::White),
    });
    Ok((Some(decal), wall))
}

/// The four backdrops on the world's edge, facing inward.
pub fn backdrops(s: &Scenario) -> Result<Vec<Face>, WorldError> {
    let [n, e] = s.world.size_m;
    let hgt = s.world.backdrop_height_m;
    let sides = [
        (
            Vector3::new(n / 2.0, 0.0, 0.0),
            Vector3::new(-1.0, 0.0, 0.0),
            e,
        ),
        (
            Vector3::new(-n / 2.0, 0.0, 0.0),
            Vector3::new(1.0, 0.0, 0.0),
            e,
        ),
        (
            Vector3::new(0.0, e / 2.0, 0.0),
            Vector3::new(0.0, -1.0, 0.0),
            n,
        ),
        (
            Vector3::new(0.0, -e / 2.0, 0.0),
            Vector3::new(0.0, 1.0, 0.0),
            n,
        ),
    ];
    let mut out = Vec::with_capacity(4);
    for (i, (base, normal, len)) in sides.into_iter().enumerate() {
        let b = backdrop::backdrop(
            s.world.backdrop,
            len,
            hgt,
            s.seed.wrapping_add(100 + i as u64),
        )?;
        let mut face = Face::vertical(base, normal, len, hgt, b.bgr, 1.0)?;
        face.mask = Some(mip_chain(b.mask)?);
        out.push(face);
    }
    Ok(out)
}

/// The ground mip chain.
pub fn ground_model(s: &Scenario) -> Result<Ground, WorldError> {
    let g = ground::ground(s.world.ground, s.world.size_m, s.seed)?;
    let [n, e] = s.world.size_m;
    Ok(Ground {
        levels: mip_chain(g.bgr)?,
        texel_m: g.texel_m,
        tl: Vector3::new(n / 2.0, -e / 2.0, 0.0),
    })
}

/// Load every person's look: photo file, photo-folder id, or generated.
pub fn people(s: &Scenario, persons_dir: Option<&Path>) -> Result<Vec<Person>, WorldError> {
    s.people
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let sprite = look(s, i, p, persons_dir)?;
            Ok(Person {
                spec: p.clone(),
                sprite,
                walk: Walk::new(p),
                placed: false,
            })
        })
        .collect()
}

fn look(s: &Scenario, i: usize, p: &PersonSpec, dir: Option<&Path>) -> Result<Sprite, WorldError> {
    if let Some(file) = &p.photo_file {
        return sprite_from_photo_file(file, p.mask_file.as_deref());
    }
    if let (Some(id), Some(dir)) = (&p.photo, dir) {
        match Sprite::from_photo_dir(dir, id) {
            Ok(sp) => return Ok(sp),
            Err(e) => tracing::warn!("person {}: {e}; using a generated look", p.name),
        }
    }
    let seed = p.look_seed.unwrap_or(i as u64) ^ s.seed.rotate_left(17);
    let (bgr, mask) = people::generated_person(seed)?;
    let photo = framed_photo(&bgr, &mask)?;
    Sprite::from_cutout(&bgr, &mask, photo)
}

/// A generated person on a plain grey background with a margin, as a user's photo would be.
fn framed_photo(bgr: &Mat, mask: &Mat) -> Result<Mat, WorldError> {
    let pad = bgr.rows() / 10;
    let mut photo = Mat::new_rows_cols_with_default(
        bgr.rows() + 2 * pad,
        bgr.cols() + 4 * pad,
        bgr.typ(),
        opencv::core::Scalar::new(200.0, 200.0, 196.0, 0.0),
    )?;
    let mut roi = photo.roi_mut(opencv::core::Rect::new(
        2 * pad,
        pad,
        bgr.cols(),
        bgr.rows(),
    ))?;
    bgr.copy_to_masked(&mut roi, mask)?;
    Ok(photo)
}

/// Product of the factors of all light regions containing (x, y).
pub fn light_factor(regions: &[LightRegion], x: f64, y: f64) -> f64 {
    regions
        .iter()
        .filter(|r| {
            let f = heading(r.yaw_deg);
            let rt = right_of(&f);
            let d = Vector3::new(x - r.x, y - r.y, 0.0);
            d.dot(&f).abs() <= r.size_m[0] / 2.0 && d.dot(&rt).abs() <= r.size_m[1] / 2.0
        })
        .map(|r| r.factor)
        .product()
}

/// Ground polygon of a light region (corners at z = 0).
pub fn region_polygon(r: &LightRegion) -> [Vector3<f64>; 4] {
    let f = heading(r.yaw_deg) * (r.size_m[0] / 2.0);
    let rt = right_of(&heading(r.yaw_deg)) * (r.size_m[1] / 2.0);
    let c = Vector3::new(r.x, r.y, 0.0);
    [c + f - rt, c + f + rt, c - f + rt, c - f - rt]
}
