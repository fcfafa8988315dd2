//! A sequence folder (`img/` + `groundtruth_rect.txt`), its boxes and the box geometry the
//! scores use: IoU and centre error with the OTB definitions.

use std::path::{Path, PathBuf};

use opencv::core::Rect;
use serde::Serialize;

/// Why a sequence could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum SequenceError {
    /// A file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A ground-truth line is not four numbers (or NaN).
    #[error("{path}:{line}: expected x,y,w,h, got {text:?}")]
    BadLine {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// The offending text.
        text: String,
    },
    /// Ground truth and frames disagree, or nothing is visible.
    #[error("{0}")]
    Layout(String),
}

/// An axis-aligned box in continuous 0-based pixel coordinates ([x, x + w)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoxF {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl BoxF {
    /// A box from a published 1-based `x,y,w,h` (OTB: the top-left pixel is (1, 1)).
    pub fn from_one_based(v: [f64; 4]) -> Self {
        Self {
            x: v[0] - 1.0,
            y: v[1] - 1.0,
            w: v[2],
            h: v[3],
        }
    }

    /// A box from an integer rectangle.
    pub fn from_rect(r: Rect) -> Self {
        Self {
            x: r.x.into(),
            y: r.y.into(),
            w: r.width.into(),
            h: r.height.into(),
        }
    }

    /// The nearest integer rectangle (at least 1×1).
    pub fn to_rect(self) -> Rect {
        let (x, y) = (self.x.round() as i32, self.y.round() as i32);
        Rect::new(
            x,
            y,
            (self.w.round() as i32).max(1),
            (self.h.round() as i32).max(1),
        )
    }

    /// The box scaled by `s` (frames scaled to `--width`).
    pub fn scaled(self, s: f64) -> Self {
        Self {
            x: self.x * s,
            y: self.y * s,
            w: self.w * s,
            h: self.h * s,
        }
    }

    fn centre(self) -> (f64, f64) {
        (self.x + self.w / 2.0, self.y + self.h / 2.0)
    }
}

/// Intersection over union. The continuous form equals OTB's pixel-inclusive
/// form (right = x + w − 1, intersection = min(right) − max(left) + 1).
pub fn iou(a: BoxF, b: BoxF) -> f64 {
    let w = (a.x + a.w).min(b.x + b.w) - a.x.max(b.x);
    let h = (a.y + a.h).min(b.y + b.h) - a.y.max(b.y);
    if w <= 0.0 || h <= 0.0 {
        return 0.0;
    }
    let inter = w * h;
    let union = a.w * a.h + b.w * b.h - inter;
    if union > 0.0 {
        inter / union
    } else {
        0.0
    }
}

/// Distance between box centres (OTB centre = x + (w − 1)/2 in both boxes, so
/// the difference equals that of the continuous centres).
pub fn centre_error(a: BoxF, b: BoxF) -> f64 {
    let (p, q) = (a.centre(), b.centre());
    (p.0 - q.0).hypot(p.1 - q.1)
}

/// Parse a ground-truth file: one `x y w h` per line separated by commas,
/// tabs, semicolons or spaces, CRLF or LF, `NaN` (any case) for "not visible".
/// Blank lines are skipped only at the end of the file.
pub fn parse_groundtruth(text: &str, path: &Path) -> Result<Vec<Option<BoxF>>, SequenceError> {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    let used = lines
        .iter()
        .rposition(|l| !l.is_empty())
        .map_or(0, |k| k + 1);
    lines[..used]
        .iter()
        .enumerate()
        .map(|(k, line)| {
            let bad = || SequenceError::BadLine {
                path: path.to_path_buf(),
                line: k + 1,
                text: line.to_string(),
            };
            let values: Vec<f64> = line
                .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
                .filter(|s| !s.is_empty())
                .map(|s| s.parse::<f64>().map_err(|_| bad()))
                .collect::<Result<_, _>>()?;
            let v: [f64; 4] = values.try_into().map_err(|_| bad())?;
            let visible = v.iter().all(|x| x.is_finite()) && v[2] > 0.0 && v[3] > 0.0;
            Ok(visible.then(|| BoxF::from_one_based(v)))
        })
        .collect()
}

/// A sequence: its frames (sorted by file name) and one ground truth per frame.
#[derive(Debug, Clone)]
pub struct Sequence {
    /// Folder name.
    pub name: String,
    /// Frame files in order.
    pub frames: Vec<PathBuf>,
    /// Ground truth per frame (`None` = not visible), 0-based continuous pixels.
    pub truth: Vec<Option<BoxF>>,
}

impl Sequence {
    /// Load `dir` (`img/` + `groundtruth_rect.txt`).
    pub fn load(dir: &Path) -> Result<Self, SequenceError> {
        let io = |path: &Path| {
            let path = path.to_path_buf();
            move |source| SequenceError::Io { path, source }
        };
        let gt_path = dir.join("groundtruth_rect.txt");
        let text = std::fs::read_to_string(&gt_path).map_err(io(&gt_path))?;
        let truth = parse_groundtruth(&text, &gt_path)?;
        let img = dir.join("img");
        let mut frames: Vec<PathBuf> = std::fs::read_dir(&img)
            .map_err(io(&img))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| is_image(p))
            .collect();
        frames.sort();
        if frames.len() < truth.len() {
            let msg = format!(
                "{}: {} frames but {} ground-truth lines",
                dir.display(),
                frames.len(),
                truth.len()
            );
            return Err(SequenceError::Layout(msg));
        }
        if frames.len() > truth.len() {
            // OTB's own ground truth stops before the images on a few sequences (Football1's
            // 74 lines for 81 files): the frames after the last line are not scored, and a
            // user's folder that lost lines by mistake should say so.
            tracing::warn!(
                "{}: {} frames but {} ground-truth lines: the last {} frames are not scored",
                dir.display(),
                frames.len(),
                truth.len(),
                frames.len() - truth.len()
            );
        }
        frames.truncate(truth.len());
        let name = dir.file_name().map_or_else(
            || dir.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Ok(Self {
            name,
            frames,
            truth,
        })
    }

    /// Index of the first frame with a visible box (where OPE starts).
    pub fn start(&self) -> Option<usize> {
        self.truth.iter().position(Option::is_some)
    }
}

/// Whether `p` names an image file the evaluations read (jpg, jpeg, png, bmp).
pub fn is_image(p: &Path) -> bool {
    let ext = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    matches!(ext.as_deref(), Some("jpg" | "jpeg" | "png" | "bmp"))
}

/// The sequence folders under `data` (every sub-folder with a ground-truth
/// file), or only those named in `names`, sorted by name.
pub fn sequence_dirs(data: &Path, names: &[String]) -> anyhow::Result<Vec<PathBuf>> {
    if !names.is_empty() {
        return names
            .iter()
            .map(|n| {
                let dir = data.join(n);
                anyhow::ensure!(
                    dir.join("groundtruth_rect.txt").is_file(),
                    "{} is not a sequence",
                    dir.display()
                );
                Ok(dir)
            })
            .collect();
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(data)
        .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", data.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("groundtruth_rect.txt").is_file() && p.join("img").is_dir())
        .collect();
    dirs.sort();
    anyhow::ensure!(!dirs.is_empty(), "no sequences under {}", data.display());
    Ok(dirs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::track::b;

    #[test]
    fn parser_accepts_every_separator_crlf_and_nan() {
        let text = "1,2,3,4\r\n5\t6\t7\t8\r\nNaN,NaN,NaN,NaN\r\n9 10 11 12\r\n\r\n";
        let gt = parse_groundtruth(text, Path::new("gt")).unwrap();
        assert_eq!(gt.len(), 4);
        assert_eq!(gt[0], Some(b(0.0, 1.0, 3.0, 4.0)));
        assert_eq!(gt[1], Some(b(4.0, 5.0, 7.0, 8.0)));
        assert_eq!(gt[2], None);
        assert_eq!(gt[3], Some(b(8.0, 9.0, 11.0, 12.0)));
    }

    #[test]
    fn parser_reports_the_bad_line() {
        let err = parse_groundtruth("1,2,3,4\n1,2,x,4\n", Path::new("gt")).unwrap_err();
        assert!(
            matches!(err, SequenceError::BadLine { line: 2, .. }),
            "{err}"
        );
        assert!(parse_groundtruth("1,2,3\n", Path::new("gt")).is_err());
    }

    /// A sequence folder with `images` empty image files and `gt` as its ground truth.
    fn folder(images: usize, gt: &str) -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        std::fs::create_dir(dir.path().join("img")).unwrap();
        for i in 0..images {
            std::fs::write(dir.path().join(format!("img/{:04}.jpg", i + 1)), b"").unwrap();
        }
        std::fs::write(dir.path().join("img/notes.txt"), b"not a frame").unwrap();
        std::fs::write(dir.path().join("groundtruth_rect.txt"), gt).unwrap();
        dir
    }

    #[test]
    fn frames_beyond_the_ground_truth_are_dropped_and_too_few_frames_refused() {
        let gt = "NaN,NaN,NaN,NaN\n1,2,3,4\n";
        let seq = Sequence::load(folder(3, gt).path()).unwrap();
        assert_eq!(seq.truth.len(), 2);
        let names: Vec<_> = seq.frames.iter().map(|f| f.file_name().unwrap()).collect();
        assert_eq!(names, ["0001.jpg", "0002.jpg"]);
        assert_eq!(
            seq.start(),
            Some(1),
            "scoring starts at the first visible box"
        );
        let err = Sequence::load(folder(1, gt).path()).unwrap_err();
        assert!(matches!(err, SequenceError::Layout(_)), "{err}");
    }

    #[test]
    fn iou_matches_the_pixel_inclusive_form() {
        // OTB: [1..10] vs [6..15] in x, same y → 5/15.
        assert!((iou(b(0.0, 0.0, 10.0, 10.0), b(5.0, 0.0, 10.0, 10.0)) - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(iou(b(0.0, 0.0, 5.0, 5.0), b(10.0, 10.0, 5.0, 5.0)), 0.0);
        assert_eq!(iou(b(1.0, 1.0, 4.0, 4.0), b(1.0, 1.0, 4.0, 4.0)), 1.0);
    }
}
