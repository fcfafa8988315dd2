//! Video frames for timing detectors at the station's frame size
//! (evaluation.md: the GHD speed target is per 640×360 frame).

use std::path::{Path, PathBuf};

use anyhow::{anyhow, Context};
use opencv::core::{Mat, Rect, Size};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};

use super::track::is_image;

/// The drone's video size (drone.md §2: 640×360 H.264).
pub const FRAME_SIZE: (i32, i32) = (640, 360);

/// Image files of `dir` (jpg, jpeg, png, bmp), in name order.
fn image_files(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read frames folder {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| is_image(p))
        .collect();
    files.sort();
    Ok(files)
}

/// `img` scaled to cover `size` and centre-cropped to it: people keep their
/// proportions whatever the source's aspect ratio.
pub fn cover(img: &Mat, size: (i32, i32)) -> anyhow::Result<Mat> {
    let (w, h) = (img.cols(), img.rows());
    if w < 1 || h < 1 {
        return Err(anyhow!("empty frame"));
    }
    let s = (f64::from(size.0) / f64::from(w)).max(f64::from(size.1) / f64::from(h));
    let scaled = Size::new(
        ((f64::from(w) * s).round() as i32).max(size.0),
        ((f64::from(h) * s).round() as i32).max(size.1),
    );
    let mut big = Mat::default();
    imgproc::resize(img, &mut big, scaled, 0.0, 0.0, imgproc::INTER_AREA)?;
    let crop = Rect::new(
        (scaled.width - size.0) / 2,
        (scaled.height - size.1) / 2,
        size.0,
        size.1,
    );
    Ok(Mat::roi(&big, crop)?.try_clone()?)
}

/// Every `step`-th image of `dir` (from the first, in name order) as a BGR frame of
/// [`FRAME_SIZE`]; an error when the folder holds none or one cannot be read.
pub fn load(dir: &Path, step: usize) -> anyhow::Result<Vec<Mat>> {
    let files: Vec<PathBuf> = image_files(dir)?.into_iter().step_by(step.max(1)).collect();
    if files.is_empty() {
        return Err(anyhow!("no images (jpg, png, bmp) in {}", dir.display()));
    }
    files
        .iter()
        .map(|p| {
            let name = p
                .to_str()
                .ok_or_else(|| anyhow!("non-UTF-8 path {}", p.display()))?;
            let img = imgcodecs::imread(name, imgcodecs::IMREAD_COLOR)?;
            if img.empty() {
                return Err(anyhow!("cannot read image {}", p.display()));
            }
            cover(&img, FRAME_SIZE)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Scalar, Vector, CV_8UC3};

    #[test]
    fn cover_keeps_the_aspect_and_crops_the_centre() {
        // A 4:3 frame whose left and right quarters are black, the centre white.
        let mut img =
            Mat::new_rows_cols_with_default(300, 400, CV_8UC3, Scalar::all(255.0)).expect("mat");
        for x in [0, 350] {
            let mut side = Mat::roi_mut(&mut img, Rect::new(x, 0, 50, 300)).expect("roi");
            side.set_to_def(&Scalar::all(0.0)).expect("fill");
        }
        let out = cover(&img, FRAME_SIZE).expect("cover");
        assert_eq!((out.cols(), out.rows()), FRAME_SIZE);
        // Scaled by 1.6 to 640×480, 60 rows cut top and bottom: the black sides
        // (80 px each) stay, so the first column is black and the centre white.
        let px = |x: i32, y: i32| *out.at_2d::<opencv::core::Vec3b>(y, x).expect("px");
        assert_eq!(px(0, 180)[0], 0);
        assert_eq!(px(320, 180)[0], 255);
        assert_eq!(px(100, 180)[0], 255);
    }

    #[test]
    fn every_nth_frame_is_loaded_in_name_order() {
        let dir = std::env::temp_dir().join(format!("pursuit-step-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        for i in 0..5 {
            let grey =
                Mat::new_rows_cols_with_default(36, 64, CV_8UC3, Scalar::all(f64::from(i * 50)))
                    .expect("mat");
            let name = dir.join(format!("{i:04}.png"));
            imgcodecs::imwrite(name.to_str().expect("utf-8"), &grey, &Vector::new())
                .expect("write");
        }
        let frames = load(&dir, 2).expect("frames");
        let level = |m: &Mat| {
            m.at_2d::<opencv::core::Vec3b>(0, 0)
                .map(|p| p[0])
                .expect("px")
        };
        assert_eq!(
            frames.iter().map(level).collect::<Vec<_>>(),
            vec![0, 100, 200]
        );
        assert!(frames.iter().all(|m| (m.cols(), m.rows()) == FRAME_SIZE));
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_folder_without_images_is_an_error() {
        let dir = std::env::temp_dir().join(format!("pursuit-frames-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        std::fs::write(dir.join("notes.txt"), "no frames here").expect("write");
        let err = load(&dir, 1).expect_err("no images");
        assert!(err.to_string().contains("no images"), "{err}");
        std::fs::remove_dir_all(&dir).ok();
    }
}
