//! The named colour-identification methods compared by `pursuit eval colour`
//! (evaluation.md): `hue`, `hsv`, `hsl`, `hcv`, `hcl`, `amt`, `amt-hpb`, `cce`,
//! `hpb-sphere1` … `hpb-cylinder2`.

use std::fmt;
use std::str::FromStr;

use opencv::core::Mat;

use super::amt::{amt, hue_filter, Selection};
use super::hpb::HpbVariant;
use super::maths::ClassicSpace;
use super::segment::{corner_mask, segment, Corner};
use super::{cce, ColourConfig, ColourError, Space};

/// One way of finding the pixels of a desired hue.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    /// Plain ±30° hue filter.
    Hue,
    /// AMT with a classic space forced.
    Fixed(ClassicSpace),
    /// AMT with adaptive space selection (§1.2).
    Amt,
    /// AMT over the HPB variant fixed in [`ColourConfig::hpb_variant`].
    AmtHpb,
    /// Nearest-corner segmentation of the CCE-enhanced image, the corner of the hue (§1.1).
    Cce,
    /// AMT forced to one HPB variant.
    Hpb(HpbVariant),
}

impl Method {
    /// Every method, in the order of evaluation.md.
    pub fn all() -> Vec<Method> {
        let mut all = vec![Method::Hue];
        all.extend(ClassicSpace::ALL.map(Method::Fixed));
        all.extend([Method::Amt, Method::AmtHpb, Method::Cce]);
        all.extend(HpbVariant::ALL.map(Method::Hpb));
        all
    }

    /// The method's name on the command line and in the JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Hue => "hue",
            Method::Fixed(s) => s.name(),
            Method::Amt => "amt",
            Method::AmtHpb => "amt-hpb",
            Method::Cce => "cce",
            Method::Hpb(v) => v.name(),
        }
    }

    /// Binary mask (`CV_8UC1`, 255 = identified) of the pixels of hue `desired_hue` in a BGR
    /// 8-bit image.
    pub fn find(self, img: &Mat, desired_hue: f64, cfg: &ColourConfig) -> Result<Mat, ColourError> {
        let fixed = |space| amt(img, desired_hue, Selection::Fixed(space), cfg).map(|r| r.mask);
        match self {
            Method::Hue => hue_filter(img, desired_hue, cfg),
            Method::Fixed(s) => fixed(Space::Classic(s)),
            Method::Amt => amt(img, desired_hue, Selection::Adaptive, cfg).map(|r| r.mask),
            Method::AmtHpb => fixed(Space::Hpb(cfg.hpb_variant)),
            Method::Hpb(v) => fixed(Space::Hpb(v)),
            Method::Cce => {
                let labels = segment(&cce::enhance(img, cfg)?)?;
                corner_mask(&labels, Corner::for_hue(desired_hue))
            }
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Method {
    type Err = ColourError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let all = Method::all();
        all.iter()
            .find(|m| m.name().eq_ignore_ascii_case(s.trim()))
            .copied()
            .ok_or_else(|| {
                let known: Vec<_> = all.iter().map(|m| m.name()).collect();
                ColourError::UnknownMethod(s.to_string(), known.join(","))
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_rejected() {
        let all = Method::all();
        assert_eq!(all.len(), 14);
        for m in &all {
            assert_eq!(m.name().parse::<Method>().ok(), Some(*m));
        }
        let err = "hsx".parse::<Method>().unwrap_err();
        assert!(err.to_string().contains("hsx") && err.to_string().contains("amt-hpb"));
    }
}
