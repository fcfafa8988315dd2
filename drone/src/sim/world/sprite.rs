//! Person sprites: a cut-out (colour + mask) cropped to the person, with a mip chain so
//! far-away people are not aliased (issue 4 item 2).

use super::body;
use super::error::WorldError;
use opencv::core::{self, Mat, Rect, Scalar, Size, CV_32F};
use opencv::imgproc::{self, INTER_AREA};
use opencv::prelude::*;
use std::path::Path;

/// Height of the largest mip level (px); a person filling the 360-row frame needs no more.
const MAX_HEIGHT_PX: i32 = 480;
/// Smallest mip level height (px).
const MIN_HEIGHT_PX: i32 = 12;

/// One resolution of a sprite.
pub struct SpriteLevel {
    /// Colour, with the background filled by nearby person colours (no halo when filtered).
    pub bgr: Mat,
    /// Coverage: 255 = person.
    pub mask: Mat,
}

/// A person's appearance, cropped to the mask's bounding box (so the sprite's top row is
/// the head top and its bottom row the soles).
pub struct Sprite {
    levels: Vec<SpriteLevel>,
    /// Width / height of the crop.
    pub aspect: f64,
    /// Horizontal extent of the mask within the upper-body band (fractions of the width).
    pub upper_x: (f64, f64),
    /// Share of the crop's pixels that are person.
    pub fill: f64,
    /// The photo this sprite came from (what a user would upload as the target's photo).
    pub photo: Mat,
}

impl Sprite {
    /// Build from a colour image and a mask of the same size (mask > 127 = person).
    pub fn from_cutout(bgr: &Mat, mask: &Mat, photo: Mat) -> Result<Sprite, WorldError> {
        let mut bin = Mat::default();
        imgproc::threshold(mask, &mut bin, 127.0, 255.0, imgproc::THRESH_BINARY)?;
        let r = imgproc::bounding_rect(&bin)?;
        if r.width < 4 || r.height < 8 {
            return Err(WorldError::Photo {
                path: "<cut-out>".into(),
                reason: "the mask holds no person".into(),
            });
        }
        let crop_bgr = bgr.roi(r)?.try_clone()?;
        let crop_mask = bin.roi(r)?.try_clone()?;
        let mut levels = Vec::new();
        let scale = (f64::from(MAX_HEIGHT_PX) / f64::from(r.height)).min(1.0);
        let mut level = resized(&crop_bgr, &crop_mask, scale)?;
        loop {
            let next_h = level.mask.rows() / 2;
            let next = (next_h >= MIN_HEIGHT_PX).then(|| resized(&level.bgr, &level.mask, 0.5));
            levels.push(level);
            match next {
                Some(n) => level = n?,
                None => break,
            }
        }
        for l in &mut levels {
            bleed_background(l)?;
        }
        let base = &levels[0].mask;
        Ok(Sprite {
            aspect: f64::from(r.width) / f64::from(r.height),
            upper_x: upper_extent(base)?,
            fill: f64::from(core::count_non_zero(base)?)
                / (f64::from(base.rows()) * f64::from(base.cols())),
            levels,
            photo,
        })
    }

    /// A photo-folder person: `<dir>/photos/<id>.jpg` cut out by `<dir>/masks/<id>.png`.
    pub fn from_photo_dir(dir: &Path, id: &str) -> Result<Sprite, WorldError> {
        let photo = read(
            &dir.join("photos").join(format!("{id}.jpg")),
            opencv::imgcodecs::IMREAD_COLOR,
        )?;
        let mask_path = dir.join("masks").join(format!("{id}.png"));
        let mask = read(&mask_path, opencv::imgcodecs::IMREAD_GRAYSCALE)?;
        if mask.size()? != photo.size()? {
            return Err(WorldError::Photo {
                path: mask_path,
                reason: "mask and photo sizes differ".into(),
            });
        }
        Sprite::from_cutout(&photo, &mask, photo.clone())
    }

    /// The level whose height is the smallest ≥ `h_px` (or the largest).
    pub fn level_for(&self, h_px: f64) -> &SpriteLevel {
        self.levels
            .iter()
            .rev()
            .find(|l| f64::from(l.mask.rows()) >= h_px)
            .unwrap_or(&self.levels[0])
    }
}

/// Read an image, with a typed error naming the file.
pub fn read(path: &Path, flags: i32) -> Result<Mat, WorldError> {
    let err = |reason: String| WorldError::Photo {
        path: path.to_path_buf(),
        reason,
    };
    if !path.is_file() {
        return Err(err("no such file".into()));
    }
    let m = opencv::imgcodecs::imread(path, flags).map_err(|e| err(e.to_string()))?;
    if m.empty() {
        return Err(err("not a readable image".into()));
    }
    Ok(m)
}

fn resized(bgr: &Mat, mask: &Mat, scale: f64) -> Result<SpriteLevel, WorldError> {
    if (scale - 1.0).abs() < 1e-9 {
        return Ok(SpriteLevel {
            bgr: bgr.try_clone()?,
            mask: mask.try_clone()?,
        });
    }
    let size = Size::new(
        ((f64::from(bgr.cols()) * scale).round() as i32).max(1),
        ((f64::from(bgr.rows()) * scale).round() as i32).max(1),
    );
    let (mut b, mut m, mut mb) = (Mat::default(), Mat::default(), Mat::default());
    imgproc::resize(bgr, &mut b, size, 0.0, 0.0, INTER_AREA)?;
    imgproc::resize(mask, &mut m, size, 0.0, 0.0, INTER_AREA)?;
    imgproc::threshold(&m, &mut mb, 127.0, 255.0, imgproc::THRESH_BINARY)?;
    Ok(SpriteLevel { bgr: b, mask: mb })
}

/// Replace background colours by a normalised blur of the person's colours, so bilinear
/// filtering at the silhouette does not mix in the photo's backdrop (a light halo).
fn bleed_background(l: &mut SpriteLevel) -> Result<(), WorldError> {
    let mut masked = Mat::new_size_with_default(l.bgr.size()?, l.bgr.typ(), Scalar::all(0.0))?;
    l.bgr.copy_to_masked(&mut masked, &l.mask)?;
    let (mut fgf, mut mf, mut bf, mut bm, mut eps) = (
        Mat::default(),
        Mat::default(),
        Mat::default(),
        Mat::default(),
        Mat::default(),
    );
    masked.convert_to(&mut fgf, CV_32F, 1.0, 0.0)?;
    l.mask.convert_to(&mut mf, CV_32F, 1.0 / 255.0, 0.0)?;
    let k = Size::new(15, 15);
    imgproc::blur(
        &fgf,
        &mut bf,
        k,
        core::Point::new(-1, -1),
        core::BORDER_REPLICATE,
    )?;
    imgproc::blur(
        &mf,
        &mut bm,
        k,
        core::Point::new(-1, -1),
        core::BORDER_REPLICATE,
    )?;
    core::max(&bm, &Scalar::all(1e-3), &mut eps)?;
    let mut bm3 = Mat::default();
    core::merge(
        &core::Vector::<Mat>::from_iter([eps.clone(), eps.clone(), eps]),
        &mut bm3,
    )?;
    let (mut filled, mut filled8, mut inv) = (Mat::default(), Mat::default(), Mat::default());
    core::divide2(&bf, &bm3, &mut filled, 1.0, -1)?;
    filled.convert_to(&mut filled8, l.bgr.typ(), 1.0, 0.0)?;
    core::bitwise_not(&l.mask, &mut inv, &core::no_array())?;
    filled8.copy_to_masked(&mut l.bgr, &inv)?;
    Ok(())
}

/// Mask extent (fractions of the width) over the rows of the body model's upper-body band.
fn upper_extent(mask: &Mat) -> Result<(f64, f64), WorldError> {
    let h = f64::from(mask.rows());
    let (top, bottom) = body::upper_band_from_top();
    let r0 = (top * h).floor() as i32;
    let r1 = ((bottom * h).ceil() as i32).min(mask.rows());
    let band = mask.roi(Rect::new(0, r0, mask.cols(), (r1 - r0).max(1)))?;
    let r = imgproc::bounding_rect(&band)?;
    if r.width == 0 {
        return Ok((0.0, 1.0));
    }
    let w = f64::from(mask.cols());
    Ok((f64::from(r.x) / w, f64::from(r.x + r.width) / w))
}
