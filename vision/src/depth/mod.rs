//! Depth calibration (drone.md §4.2): find the calibration template (red, green and blue
//! 55 mm squares, red in the middle) with AMT and measure it sub-pixel (`template`), recover
//! the camera's focal length from sizes seen at known steps (`focal`), and turn a size into a
//! distance, D = f H / h.

pub mod focal;
pub mod template;

#[cfg(test)]
mod render;

use serde::{Deserialize, Serialize};

pub use focal::{depth_mm, recover_focal_length, CalibrationSample};
pub use template::{detect_template, SquareMeasure, TemplateSample};

use crate::colour::ColourError;

/// Why a depth step failed. Nothing is changed when one is returned.
#[derive(Debug, thiserror::Error)]
pub enum DepthError {
    /// The colour method failed (bad image).
    #[error(transparent)]
    Colour(#[from] ColourError),
    /// OpenCV failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
    /// No pixel of this square's colour was identified.
    #[error("the {0} square of the template was not found")]
    SquareNotFound(&'static str),
    /// The green and blue squares' sizes differ by more than the tolerance: the template is
    /// not parallel to the image plane (drone.md §4.2).
    #[error("template not parallel to the camera: green {green:.2} px vs blue {blue:.2} px (more than {tolerance:.0} % apart)", tolerance = tolerance * 100.0)]
    NotParallel {
        /// Green square side, px.
        green: f64,
        /// Blue square side, px.
        blue: f64,
        /// Allowed relative difference.
        tolerance: f64,
    },
    /// The red square is not between the green and blue ones.
    #[error("the red square is not between the green and blue squares")]
    Layout,
    /// A calibration sample is unusable.
    #[error("calibration sample {index}: {why}")]
    BadSample {
        /// Index of the sample in the input.
        index: usize,
        /// What is wrong with it.
        why: &'static str,
    },
    /// No step between samples changed the measured size, so f cannot be computed.
    #[error("no calibration step changed the measured size (need at least two distinct sizes)")]
    NoUsableStep,
    /// A size or focal length that is not a positive finite number.
    #[error("{what} must be a positive finite number, got {value}")]
    NotPositive {
        /// Which quantity.
        what: &'static str,
        /// The value given.
        value: f64,
    },
}

/// Every tunable of depth calibration (drone.md §4.2), defaults as specified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DepthConfig {
    /// Side H of the template's squares, mm: 55 (drone.md §4.2).
    pub square_mm: f64,
    /// Largest relative difference of the green and blue sizes for a sample to count: 2 %.
    pub parallel_tolerance: f64,
    /// A calibration step whose size changes by no more than this (px) is skipped (drone.md
    /// §4.2: "skipping steps where h did not change").
    pub min_size_change_px: f64,
    /// Hue of the red square, degrees.
    pub red_hue: f64,
    /// Hue of the green square, degrees.
    pub green_hue: f64,
    /// Hue of the blue square, degrees.
    pub blue_hue: f64,
    /// Refine the mask area with the partial coverage of its edge pixels (see
    /// [`template::measure_square`]); off = plain √(mask area).
    pub subpixel_edges: bool,
}

impl Default for DepthConfig {
    fn default() -> Self {
        Self {
            square_mm: 55.0,
            parallel_tolerance: 0.02,
            min_size_change_px: 1e-6,
            red_hue: 0.0,
            green_hue: 120.0,
            blue_hue: 240.0,
            subpixel_edges: true,
        }
    }
}
