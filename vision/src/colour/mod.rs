//! Colour methods (vision.md §1): the shared colour maths and classic hue spaces (`maths`),
//! CCE enhancement (`cce`) with the 8-corner segmentation (`segment`), AMT thresholding
//! (`amt`), the HPB colour model (`hpb`), the channel spaces AMT can work in (`space`) and the
//! named identification methods the evaluation compares (`method`).
//!
//! Everything is pure: BGR 8-bit `Mat`s in, `Mat`s out, tunables in [`ColourConfig`].

pub mod amt;
pub mod cce;
pub mod hpb;
mod image;
pub mod maths;
pub mod method;
pub mod segment;
pub mod space;

use serde::{Deserialize, Serialize};

pub use amt::{amt, AmtResult, Analysis, Limits, Selection};
pub use hpb::HpbVariant;
pub use maths::{Channels, ClassicSpace, Rgb};
pub use method::Method;
pub use space::Space;

/// Why a colour method could not run. Nothing is changed when one is returned.
#[derive(Debug, thiserror::Error)]
pub enum ColourError {
    /// The input image has no pixels.
    #[error("the image is empty")]
    EmptyImage,
    /// The input `Mat` has the wrong OpenCV type.
    #[error("wrong image type: expected OpenCV type {expected}, found {found}")]
    WrongType {
        /// Expected OpenCV type code (e.g. `CV_8UC3`).
        expected: i32,
        /// The type code found.
        found: i32,
    },
    /// The region of interest is empty or not inside the image.
    #[error("region of interest {x},{y},{w}x{h} is empty or outside the {cols}x{rows} image")]
    BadRoi {
        /// Left column.
        x: i32,
        /// Top row.
        y: i32,
        /// Width.
        w: i32,
        /// Height.
        h: i32,
        /// Image width.
        cols: i32,
        /// Image height.
        rows: i32,
    },
    /// The region of interest has no chromatic pixel, so it has no hue.
    #[error("the region of interest has no chromatic pixel (chroma below {0}), so no hue")]
    NoHue(f64),
    /// A method name that is not one of [`Method::all`].
    #[error("unknown colour method `{0}` (known: {1})")]
    UnknownMethod(String, String),
    /// OpenCV failed.
    #[error("OpenCV: {0}")]
    OpenCv(#[from] opencv::Error),
}

/// Every tunable of the colour methods (vision.md §1), defaults as specified.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ColourConfig {
    /// Chroma from which a pixel counts as chromatic (has a hue): 0.04 (§1.2 step 1).
    pub chroma_min: f64,
    /// Half-width of the rough hue class and of the widest hue limit, degrees: 30 (§1.2).
    pub hue_window_deg: f64,
    /// B_T, the margin kept off both ends of the brightness range: 0.01 (§1.2 step 3).
    pub brightness_margin: f64,
    /// The HPB variant `amt-hpb` uses: cylinder I, the source's best overall (§1.3) — fixed
    /// here, never picked on evaluation data.
    pub hpb_variant: HpbVariant,
    /// CCE strength in [0, 1]: 1 = the enhancement of §1.1, 0 = the original image.
    pub cce_strength: f64,
    /// Lower bound of the CCE chroma threshold C_T: 1/8 (§1.1 step 1).
    pub cce_chroma_floor: f64,
    /// The CCE threshold's offset: C_T = max(floor, offset − C̄) with offset 1/4 (§1.1 step 1).
    pub cce_chroma_offset: f64,
}

impl Default for ColourConfig {
    fn default() -> Self {
        Self {
            chroma_min: 0.04,
            hue_window_deg: 30.0,
            brightness_margin: 0.01,
            hpb_variant: HpbVariant::Cylinder1,
            cce_strength: 1.0,
            cce_chroma_floor: 0.125,
            cce_chroma_offset: 0.25,
        }
    }
}
