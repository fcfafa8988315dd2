//! Focal-length recovery and depth from size (drone.md §4.2).
//!
//! With D = f H / h at every sample, a move ΔD between samples i−1 and i gives
//! f = h_i h_{i−1} ΔD / (H |h_i − h_{i−1}|); the calibration averages that over the steps,
//! skipping steps where h did not change (the formula would divide by zero, and an unchanged
//! size means the move was not seen).

use serde::{Deserialize, Serialize};

use super::{DepthConfig, DepthError};

/// One calibration sample: the red square's size and the distance moved since the previous
/// sample (ignored for the first sample; its sign does not matter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CalibrationSample {
    /// Red square side h_i, px.
    pub size_px: f64,
    /// Distance moved since the previous sample ΔD, mm.
    pub moved_mm: f64,
}

/// f in px: the mean over steps of h_i h_{i−1} ΔD / (H |h_i − h_{i−1}|), unchanged steps skipped.
pub fn recover_focal_length(
    samples: &[CalibrationSample],
    cfg: &DepthConfig,
) -> Result<f64, DepthError> {
    for (index, s) in samples.iter().enumerate() {
        if !(s.size_px.is_finite() && s.size_px > 0.0) {
            return Err(DepthError::BadSample {
                index,
                why: "size is not a positive number",
            });
        }
        if index > 0 && !s.moved_mm.is_finite() {
            return Err(DepthError::BadSample {
                index,
                why: "moved distance is not finite",
            });
        }
    }
    let estimates: Vec<f64> = samples
        .windows(2)
        .filter_map(|w| {
            let (prev, cur) = (w[0].size_px, w[1].size_px);
            let change = (cur - prev).abs();
            (change > cfg.min_size_change_px && w[1].moved_mm != 0.0)
                .then(|| cur * prev * w[1].moved_mm.abs() / (cfg.square_mm * change))
        })
        .collect();
    if estimates.is_empty() {
        return Err(DepthError::NoUsableStep);
    }
    Ok(estimates.iter().sum::<f64>() / estimates.len() as f64)
}

/// Distance D = f H / h in mm of a square of side `size_px` seen with focal length `focal_px`
/// (valid near the image centre, drone.md §4.2).
pub fn depth_mm(focal_px: f64, size_px: f64, cfg: &DepthConfig) -> Result<f64, DepthError> {
    for (what, value) in [("focal length", focal_px), ("size", size_px)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(DepthError::NotPositive { what, value });
        }
    }
    Ok(focal_px * cfg.square_mm / size_px)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples of a 55 mm square seen with f = 560 px from 500 mm, `steps` moves of 50 mm
    /// away; the moves listed in `stuck` are reported but not made (h does not change).
    /// A small deterministic measurement error (±0.02 px) is added.
    fn synthetic(steps: usize, stuck: &[usize]) -> Vec<CalibrationSample> {
        let mut d = 500.0;
        let mut out = vec![];
        let mut last = 0.0;
        for i in 0..=steps {
            if i > 0 && !stuck.contains(&i) {
                d += 50.0;
            }
            let noise = 0.02 * ((i * 7919 % 13) as f64 / 6.0 - 1.0);
            let h = if stuck.contains(&i) {
                last
            } else {
                560.0 * 55.0 / d + noise
            };
            last = h;
            out.push(CalibrationSample {
                size_px: h,
                moved_mm: if i == 0 { 0.0 } else { 50.0 },
            });
        }
        out
    }

    #[test]
    fn focal_length_recovered_within_1_percent_with_unchanged_steps() {
        let samples = synthetic(20, &[4, 11, 12]);
        assert_eq!(samples[4].size_px, samples[3].size_px);
        let f = recover_focal_length(&samples, &DepthConfig::default()).expect("f");
        assert!((f - 560.0).abs() / 560.0 < 0.01, "f = {f}");
    }

    #[test]
    fn unchanged_steps_are_skipped_not_averaged_in() {
        // Exact data: every used step gives exactly 560; a stuck step would give ∞ or a wrong f.
        let mut samples = synthetic(10, &[3]);
        for (i, s) in samples.iter_mut().enumerate() {
            let d = 500.0 + 50.0 * (i.saturating_sub(usize::from(i >= 3))) as f64;
            s.size_px = 560.0 * 55.0 / d;
        }
        let f = recover_focal_length(&samples, &DepthConfig::default()).expect("f");
        assert!((f - 560.0).abs() < 1e-9, "f = {f}");
    }

    #[test]
    fn bad_samples_are_typed_errors() {
        let cfg = DepthConfig::default();
        let same = [CalibrationSample {
            size_px: 30.0,
            moved_mm: 50.0,
        }; 3];
        assert!(matches!(
            recover_focal_length(&same, &cfg),
            Err(DepthError::NoUsableStep)
        ));
        assert!(matches!(
            recover_focal_length(&[], &cfg),
            Err(DepthError::NoUsableStep)
        ));
        let bad = [
            CalibrationSample {
                size_px: 30.0,
                moved_mm: 0.0,
            },
            CalibrationSample {
                size_px: f64::NAN,
                moved_mm: 50.0,
            },
        ];
        assert!(matches!(
            recover_focal_length(&bad, &cfg),
            Err(DepthError::BadSample { index: 1, .. })
        ));
        assert!(matches!(
            depth_mm(560.0, 0.0, &cfg),
            Err(DepthError::NotPositive { .. })
        ));
    }

    #[test]
    fn depth_from_size() {
        let d = depth_mm(560.0, 30.8, &DepthConfig::default()).expect("depth");
        assert!((d - 1000.0).abs() < 1e-9);
    }
}
