//! Cut a person out of any photo with OpenCV GrabCut (issue 4 item 2, `pursuit sim
//! --person PHOTO`): a simple stand-in until the GHD mask refines it (drone.md §3).

use super::error::WorldError;
use super::sprite::{read, Sprite};
use opencv::core::{self, Mat, Rect, Scalar, Size, CV_8UC1};
use opencv::imgproc;
use opencv::prelude::*;
use std::path::Path;

/// GrabCut works on a copy at most this many pixels on its long side (speed).
const WORK_SIDE_PX: f64 = 320.0;
/// Margins of the initial "probably person" rectangle (share of width, of height): a
/// full-body photo has the person roughly centred and nearly full height.
const MARGINS: (f64, f64) = (0.12, 0.02);
/// GrabCut iterations.
const ITERATIONS: i32 = 5;

/// Person mask (255 = person) of a full-body photo, the largest GrabCut foreground blob.
pub fn grabcut_mask(photo: &Mat) -> Result<Mat, WorldError> {
    let s = (WORK_SIDE_PX / f64::from(photo.cols().max(photo.rows()))).min(1.0);
    let mut small = Mat::default();
    imgproc::resize(
        photo,
        &mut small,
        Size::new(0, 0),
        s,
        s,
        imgproc::INTER_AREA,
    )?;
    let (w, h) = (small.cols(), small.rows());
    let (mx, my) = (
        (f64::from(w) * MARGINS.0) as i32,
        (f64::from(h) * MARGINS.1) as i32,
    );
    let rect = Rect::new(mx, my, w - 2 * mx, h - 2 * my);
    let mut gc = Mat::new_rows_cols_with_default(h, w, CV_8UC1, Scalar::all(0.0))?;
    let (mut bgd, mut fgd) = (Mat::default(), Mat::default());
    imgproc::grab_cut(
        &small,
        &mut gc,
        rect,
        &mut bgd,
        &mut fgd,
        ITERATIONS,
        imgproc::GC_INIT_WITH_RECT,
    )?;
    // GC_FGD = 1 and GC_PR_FGD = 3 have bit 0 set.
    let (mut fg, mut fg255) = (Mat::default(), Mat::default());
    core::bitwise_and(&gc, &Scalar::all(1.0), &mut fg, &core::no_array())?;
    fg.convert_to(&mut fg255, CV_8UC1, 255.0, 0.0)?;
    let blob = largest_blob(&fg255)?;
    let (mut full, mut bin) = (Mat::default(), Mat::default());
    imgproc::resize(
        &blob,
        &mut full,
        photo.size()?,
        0.0,
        0.0,
        imgproc::INTER_LINEAR,
    )?;
    imgproc::threshold(&full, &mut bin, 127.0, 255.0, imgproc::THRESH_BINARY)?;
    Ok(bin)
}

/// The largest 8-connected component of a binary mask.
fn largest_blob(mask: &Mat) -> Result<Mat, WorldError> {
    let (mut labels, mut stats, mut cents) = (Mat::default(), Mat::default(), Mat::default());
    let n = imgproc::connected_components_with_stats(
        mask,
        &mut labels,
        &mut stats,
        &mut cents,
        8,
        core::CV_32S,
    )?;
    let best = (1..n)
        .max_by_key(|&i| {
            stats
                .at_2d::<i32>(i, imgproc::CC_STAT_AREA)
                .copied()
                .unwrap_or(0)
        })
        .unwrap_or(0);
    let mut out = Mat::default();
    core::compare(
        &labels,
        &Scalar::all(f64::from(best)),
        &mut out,
        core::CMP_EQ,
    )?;
    if best == 0 {
        out.set_to(&Scalar::all(0.0), &core::no_array())?;
    }
    Ok(out)
}

/// A sprite from any photo file: cut out by `mask_file` when given, else by GrabCut.
pub fn sprite_from_photo_file(
    photo: &Path,
    mask_file: Option<&Path>,
) -> Result<Sprite, WorldError> {
    let img = read(photo, opencv::imgcodecs::IMREAD_COLOR)?;
    let mask = match mask_file {
        Some(m) => read(m, opencv::imgcodecs::IMREAD_GRAYSCALE)?,
        None => grabcut_mask(&img)?,
    };
    if mask.size()? != img.size()? {
        return Err(WorldError::Photo {
            path: photo.to_path_buf(),
            reason: "mask and photo sizes differ".into(),
        });
    }
    Sprite::from_cutout(&img, &mask, img.clone()).map_err(|e| match e {
        WorldError::Photo { reason, .. } => WorldError::Photo {
            path: photo.to_path_buf(),
            reason,
        },
        other => other,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grabcut_finds_a_figure_on_a_plain_background() {
        // A dark upright figure on a light, textured-free backdrop.
        let mut img = Mat::new_rows_cols_with_default(
            300,
            200,
            core::CV_8UC3,
            Scalar::new(200.0, 210.0, 220.0, 0.0),
        )
        .unwrap();
        imgproc::rectangle(
            &mut img,
            Rect::new(80, 30, 40, 240),
            Scalar::new(40.0, 30.0, 140.0, 0.0),
            -1,
            imgproc::LINE_8,
            0,
        )
        .unwrap();
        let m = grabcut_mask(&img).unwrap();
        let r = imgproc::bounding_rect(&m).unwrap();
        assert!((r.x - 80).abs() <= 4 && (r.width - 40).abs() <= 8, "{r:?}");
        assert!((r.height - 240).abs() <= 10, "{r:?}");
    }

    #[test]
    fn missing_photo_is_a_typed_error() {
        let e = sprite_from_photo_file(Path::new("/nonexistent.jpg"), None)
            .err()
            .unwrap();
        assert!(matches!(e, WorldError::Photo { .. }));
    }
}
