//! The channel spaces AMT can threshold in (vision.md §1.2, §1.3): the four classic hue spaces
//! and the six HPB variants, with a whole-image channel conversion for display and speed tests.

use opencv::core::{Mat, Vec3b, Vec3f, CV_32FC3, CV_8UC3};
use serde::{Deserialize, Serialize};

use super::hpb::HpbVariant;
use super::image::{map_pixels, rgb_of};
use super::maths::{Channels, ClassicSpace, Rgb};
use super::ColourError;

/// A (hue, purity, brightness) space.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Space {
    /// HCV, HCL, HSV or HSL.
    Classic(ClassicSpace),
    /// One of the HPB variants.
    Hpb(HpbVariant),
}

impl Space {
    /// RGB → channels in this space.
    #[inline]
    pub fn forward(self, rgb: Rgb) -> Channels {
        match self {
            Space::Classic(s) => s.forward(rgb),
            Space::Hpb(v) => v.forward(rgb),
        }
    }

    /// The space's name (`hsv`, …, `hpb-cylinder1`, …).
    pub fn name(self) -> &'static str {
        match self {
            Space::Classic(s) => s.name(),
            Space::Hpb(v) => v.name(),
        }
    }

    /// Whole image BGR 8-bit → `CV_32FC3` of (H in degrees, purity, brightness).
    pub fn channels(self, bgr: &Mat) -> Result<Mat, ColourError> {
        map_pixels(bgr, CV_8UC3, CV_32FC3, |px: &Vec3b| {
            let ch = self.forward(rgb_of(px));
            Vec3f::from([ch.hue as f32, ch.purity as f32, ch.brightness as f32])
        })
    }
}
