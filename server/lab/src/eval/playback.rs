//! How a sequence's frames are played to a tracker: decoded, scaled down to the evaluated
//! width, and with a zoom shrunk or grown about the frame's centre over the sequence.
//!
//! Why the zoom: the footage a pursuit flies on has targets whose size changes several-fold
//! (a drone pulling away from a wakeboarder), and the development sequences have few. A
//! zoom makes that change on real footage, with real texture and motion, so a tracker's
//! scale estimation is measured on a change of known size (evaluation.md §2.1's attributes
//! then tag the frames as scale change and, late in a zoom-out, small target). Frames are
//! never enlarged past their decoded size, so no detail is invented: a zoom-out starts at
//! full size and ends at the zoom's fraction; a zoom-in starts at its reciprocal and ends at
//! full size. The border the shrunken frame leaves is filled with that frame's mean colour.

use opencv::core::{self, Mat, Rect, Scalar, Size};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};

use super::track::{BoxF, Sequence};

/// The zoom range `--zoom` accepts: a tenfold change either way.
pub const ZOOM_RANGE: std::ops::RangeInclusive<f64> = 0.1..=10.0;

/// Where a decoded frame's pixels went in the played frame: x' = sx·x + ox, y' = sy·y + oy.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Placement {
    /// Horizontal scale.
    sx: f64,
    /// Vertical scale.
    sy: f64,
    /// Horizontal offset, played pixels.
    ox: f64,
    /// Vertical offset, played pixels.
    oy: f64,
}

impl Placement {
    /// A box of the decoded frame in the played frame's pixels.
    fn place(&self, b: BoxF) -> BoxF {
        BoxF {
            x: self.sx * b.x + self.ox,
            y: self.sy * b.y + self.oy,
            w: self.sx * b.w,
            h: self.sy * b.h,
        }
    }
}

/// Frames of a sequence as played, with their ground truth placed alike.
pub struct LoadedFrames {
    /// BGR frames from the start frame on.
    pub frames: Vec<Mat>,
    /// The ground truth of each played frame (same index), in its pixels; `None` where the
    /// target is not visible.
    pub truth: Vec<Option<BoxF>>,
}

/// The scale of each of `n` frames under `zoom` (the last frame's size over the first's):
/// geometric steps, the larger end at 1.
pub fn zoom_scales(n: usize, zoom: f64) -> Vec<f64> {
    let last = n.saturating_sub(1).max(1) as f64;
    (0..n)
        .map(|i| zoom.powf(i as f64 / last) / zoom.max(1.0))
        .collect()
}

/// Decode frames `start..` of `seq`, scaled down to `width` when wider, then shrunk or
/// grown over the sequence by `zoom` (module doc; `None` or 1: not zoomed).
pub fn load_frames(
    seq: &Sequence,
    start: usize,
    width: Option<i32>,
    zoom: Option<f64>,
) -> anyhow::Result<LoadedFrames> {
    if let Some(z) = zoom {
        anyhow::ensure!(
            ZOOM_RANGE.contains(&z),
            "zoom must be in [{}, {}], got {z}",
            ZOOM_RANGE.start(),
            ZOOM_RANGE.end()
        );
    }
    let paths = &seq.frames[start..];
    let scales = zoom_scales(paths.len(), zoom.unwrap_or(1.0));
    let mut frames = Vec::with_capacity(paths.len());
    let mut truth = Vec::with_capacity(paths.len());
    for ((path, &s), gt) in paths.iter().zip(&scales).zip(&seq.truth[start..]) {
        let img = imgcodecs::imread(path, imgcodecs::IMREAD_COLOR)?;
        anyhow::ensure!(!img.empty(), "cannot decode {}", path.display());
        let fit = match width {
            Some(w) if img.cols() > w => f64::from(w) / f64::from(img.cols()),
            _ => 1.0,
        };
        let full = Size::new(
            (f64::from(img.cols()) * fit).round() as i32,
            (f64::from(img.rows()) * fit).round() as i32,
        );
        let (frame, placement) = played(img, full, s)?;
        frames.push(frame);
        truth.push(gt.map(|b| placement.place(b)));
    }
    Ok(LoadedFrames { frames, truth })
}

/// `img` resized to `full` times `s`, centred on a `full`-sized canvas of its mean colour.
fn played(img: Mat, full: Size, s: f64) -> anyhow::Result<(Mat, Placement)> {
    let inner = Size::new(
        ((f64::from(full.width) * s).round() as i32).max(1),
        ((f64::from(full.height) * s).round() as i32).max(1),
    );
    let (cols, rows) = (f64::from(img.cols()), f64::from(img.rows()));
    let small = if inner == img.size()? {
        img
    } else {
        let mut out = Mat::default();
        imgproc::resize(&img, &mut out, inner, 0.0, 0.0, imgproc::INTER_AREA)?;
        out
    };
    let placement = Placement {
        sx: f64::from(inner.width) / cols,
        sy: f64::from(inner.height) / rows,
        ox: f64::from((full.width - inner.width) / 2),
        oy: f64::from((full.height - inner.height) / 2),
    };
    if inner == full {
        return Ok((small, placement));
    }
    let fill: Scalar = core::mean(&small, &core::no_array())?;
    let mut canvas = Mat::new_size_with_default(full, small.typ(), fill)?;
    let at = Rect::new(
        placement.ox as i32,
        placement.oy as i32,
        inner.width,
        inner.height,
    );
    small.copy_to(&mut Mat::roi_mut(&mut canvas, at)?)?;
    Ok((canvas, placement))
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::core::{Vec3b, CV_8UC3};
    use std::path::Path;

    #[test]
    fn a_zoom_steps_geometrically_and_never_enlarges() {
        let out = zoom_scales(5, 0.25);
        let want = [1.0, 0.25f64.powf(0.25), 0.5, 0.25f64.powf(0.75), 0.25];
        for (a, b) in out.iter().zip(want) {
            assert!((a - b).abs() < 1e-12, "{out:?}");
        }
        let grow = zoom_scales(3, 4.0);
        assert!((grow[0] - 0.25).abs() < 1e-12 && (grow[2] - 1.0).abs() < 1e-12);
        assert!((grow[1] - 0.5).abs() < 1e-12, "{grow:?}");
        assert_eq!(zoom_scales(1, 0.5), vec![1.0]);
        assert!(zoom_scales(4, 1.0).iter().all(|&s| s == 1.0));
    }

    /// A sequence of `n` 200×100 grey frames with a red 40×20 box at (120, 60), written
    /// under `dir`.
    fn red_box_sequence(dir: &Path, n: usize) -> Sequence {
        let img_dir = dir.join("img");
        std::fs::create_dir_all(&img_dir).unwrap();
        let mut gt = String::new();
        for i in 0..n {
            let mut m =
                Mat::new_rows_cols_with_default(100, 200, CV_8UC3, Scalar::all(90.0)).unwrap();
            let red = Scalar::new(0.0, 0.0, 255.0, 0.0);
            imgproc::rectangle(&mut m, Rect::new(120, 60, 40, 20), red, -1, 8, 0).unwrap();
            let path = img_dir.join(format!("{i:04}.png"));
            imgcodecs::imwrite(path.to_str().unwrap(), &m, &Vec::new().into()).unwrap();
            gt.push_str("121,61,40,20\n");
        }
        std::fs::write(dir.join("groundtruth_rect.txt"), gt).unwrap();
        Sequence::load(dir).unwrap()
    }

    fn pixel(m: &Mat, x: f64, y: f64) -> [u8; 3] {
        let p = m.at_2d::<Vec3b>(y as i32, x as i32).unwrap();
        [p[0], p[1], p[2]]
    }

    #[test]
    fn the_truth_follows_the_target_through_a_zoom_out() {
        let dir = std::env::temp_dir().join(format!("pursuit-zoom-{}", std::process::id()));
        let seq = red_box_sequence(&dir, 5);
        let played = load_frames(&seq, 0, Some(100), Some(0.5)).unwrap();
        let first = played.truth[0].unwrap();
        let last = played.truth[4].unwrap();
        assert_eq!(played.frames[4].size().unwrap(), Size::new(100, 50));
        // Width 100 halves the frames; the zoom halves the last one again, about the centre.
        assert!((first.w - 20.0).abs() < 1e-9 && (last.w - 10.0).abs() < 1e-9);
        assert!((last.x - (25.0 + 30.0)).abs() < 1e-9, "{last:?}");
        let red = [0, 0, 255];
        let (cx, cy) = (last.x + last.w / 2.0, last.y + last.h / 2.0);
        assert_eq!(pixel(&played.frames[4], cx, cy), red);
        // Just outside the placed box: the frame's grey, and past the shrunken frame the fill.
        assert_ne!(pixel(&played.frames[4], last.x - 2.0, cy), red);
        assert_ne!(pixel(&played.frames[4], 5.0, cy), red);
        assert!(load_frames(&seq, 0, None, Some(20.0)).is_err());
        std::fs::remove_dir_all(&dir).ok();
    }
}
