//! Preparing a tracking sequence for the pipeline bench: frames scaled to `--width`,
//! then centred on the drone's 640×360 frame (cropped where larger, padded black
//! where smaller), because the link's decoder only shows 640×360 frames
//! (drone.md §1.3) and the loop's cost is quoted per 640×360 frame (evaluation.md,
//! targets: "whole loop").

use opencv::core::{Mat, Rect, Scalar, Size, BORDER_CONSTANT};
use opencv::prelude::*;
use opencv::{imgcodecs, imgproc};
use pursuit_drone::video::{DISPLAY_HEIGHT, DISPLAY_WIDTH};

use crate::eval::track::{BoxF, Sequence};

/// Frames ready for encoding and the box the tracker starts from.
pub struct BenchFrames {
    /// 640×360 BGR frames, from the first frame whose ground-truth box is visible
    /// on the drone frame.
    pub frames: Vec<Mat>,
    /// The initial box on `frames[0]`, drone-frame pixels (clipped to the frame).
    pub init: Rect,
}

/// How a source frame maps onto the drone frame: scale, then shift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit {
    /// Scale factor source → `--width`.
    pub scale: f64,
    /// Size after scaling.
    pub scaled: Size,
    /// Shift added to scaled x (negative = cropped, positive = padded).
    pub dx: i32,
    /// Shift added to scaled y.
    pub dy: i32,
}

impl Fit {
    /// The fit of a `cols`×`rows` source scaled to `width`, centred on 640×360.
    pub fn new(cols: i32, rows: i32, width: i32) -> Self {
        let scale = f64::from(width) / f64::from(cols.max(1));
        let scaled = Size::new(width, ((f64::from(rows) * scale).round() as i32).max(1));
        Self {
            scale,
            scaled,
            dx: (DISPLAY_WIDTH - scaled.width) / 2,
            dy: (DISPLAY_HEIGHT - scaled.height) / 2,
        }
    }

    /// A source box (0-based continuous) on the drone frame, clipped; `None` when
    /// nothing of it is left.
    pub fn map_box(&self, b: BoxF) -> Option<Rect> {
        let s = b.scaled(self.scale);
        let moved = BoxF {
            x: s.x + f64::from(self.dx),
            y: s.y + f64::from(self.dy),
            ..s
        };
        let r = moved.to_rect() & Rect::new(0, 0, DISPLAY_WIDTH, DISPLAY_HEIGHT);
        (r.width > 1 && r.height > 1).then_some(r)
    }

    /// The source image scaled and centred on a 640×360 frame.
    pub fn apply(&self, img: &Mat) -> opencv::Result<Mat> {
        let mut scaled = Mat::default();
        imgproc::resize(img, &mut scaled, self.scaled, 0.0, 0.0, imgproc::INTER_AREA)?;
        let (crop_x, pad_x) = split(self.dx);
        let (crop_y, pad_y) = split(self.dy);
        let keep = Rect::new(
            crop_x,
            crop_y,
            self.scaled.width.min(DISPLAY_WIDTH),
            self.scaled.height.min(DISPLAY_HEIGHT),
        );
        let roi = Mat::roi(&scaled, keep)?;
        let mut out = Mat::default();
        opencv::core::copy_make_border(
            &roi,
            &mut out,
            pad_y,
            DISPLAY_HEIGHT - keep.height - pad_y,
            pad_x,
            DISPLAY_WIDTH - keep.width - pad_x,
            BORDER_CONSTANT,
            Scalar::all(0.0),
        )?;
        Ok(out)
    }
}

/// A shift split into (crop, pad): a negative shift crops, a positive one pads.
fn split(shift: i32) -> (i32, i32) {
    if shift < 0 {
        (-shift, 0)
    } else {
        (0, shift)
    }
}

/// Load `seq` from its first frame whose box is visible on the drone frame, at most
/// `max_frames` frames, each scaled to `width` and fitted to 640×360.
pub fn load(seq: &Sequence, width: i32, max_frames: Option<usize>) -> anyhow::Result<BenchFrames> {
    anyhow::ensure!(
        (16..=8192).contains(&width),
        "--width must be in 16..=8192, got {width}"
    );
    let first = seq
        .frames
        .first()
        .ok_or_else(|| anyhow::anyhow!("{}: no frames", seq.name))?;
    let probe = read(first)?;
    let fit = Fit::new(probe.cols(), probe.rows(), width);
    let (start, init) = seq
        .truth
        .iter()
        .enumerate()
        .find_map(|(i, b)| Some((i, fit.map_box((*b)?)?)))
        .ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no ground-truth box visible on the 640x360 frame",
                seq.name
            )
        })?;
    let end = max_frames.map_or(seq.frames.len(), |n| (start + n).min(seq.frames.len()));
    let frames = seq.frames[start..end]
        .iter()
        .map(|p| Ok(fit.apply(&read(p)?)?))
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok(BenchFrames { frames, init })
}

fn read(path: &std::path::Path) -> anyhow::Result<Mat> {
    let img = imgcodecs::imread(path, imgcodecs::IMREAD_COLOR)?;
    anyhow::ensure!(!img.empty(), "cannot decode {}", path.display());
    Ok(img)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn otb_size_is_scaled_then_cropped_vertically() {
        // 360x240 → 640x427 (s = 16/9), 33 rows cut above (427 − 360 = 67 → 33).
        let fit = Fit::new(360, 240, 640);
        assert_eq!(fit.scaled, Size::new(640, 427));
        assert_eq!((fit.dx, fit.dy), (0, -33));
        let b = fit
            .map_box(BoxF {
                x: 9.0,
                y: 36.0,
                w: 18.0,
                h: 54.0,
            })
            .unwrap();
        assert_eq!(b, Rect::new(16, 31, 32, 96));
        let img =
            Mat::new_rows_cols_with_default(240, 360, opencv::core::CV_8UC3, Scalar::all(9.0))
                .unwrap();
        let out = fit.apply(&img).unwrap();
        assert_eq!((out.cols(), out.rows()), (640, 360));
    }

    #[test]
    fn narrow_width_is_padded_and_off_frame_boxes_are_none() {
        let fit = Fit::new(1280, 720, 320);
        assert_eq!((fit.dx, fit.dy), (160, 90));
        let img =
            Mat::new_rows_cols_with_default(720, 1280, opencv::core::CV_8UC3, Scalar::all(200.0))
                .unwrap();
        let out = fit.apply(&img).unwrap();
        assert_eq!((out.cols(), out.rows()), (640, 360));
        let corner = *out.at_2d::<opencv::core::Vec3b>(0, 0).unwrap();
        assert_eq!(corner[0], 0, "padding is black");
        let centre = *out.at_2d::<opencv::core::Vec3b>(180, 320).unwrap();
        assert_eq!(centre[0], 200);
        assert_eq!(
            fit.map_box(BoxF {
                x: -1000.0,
                y: 0.0,
                w: 10.0,
                h: 10.0
            }),
            None
        );
    }
}
