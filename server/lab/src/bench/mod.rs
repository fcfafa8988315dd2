//! `pursuit bench`: speed measurements of the station's per-frame work
//! (evaluation.md, "`pursuit bench pipeline`"). The harness lives in the library so
//! the CLI and the tests run the same code; the CLI only parses arguments and
//! prints.
//!
//! Why percentiles rather than means: the target (evaluation.md, "whole loop: p95 ≤
//! 10 ms per 640×360 frame on one core") is about the slow frames that make the
//! video stutter, which a mean hides.

pub mod frames;
pub mod latency;
pub mod pipeline;

use serde::Serialize;

use crate::stats::percentile;

/// One row of the `stages` array of the bench JSON (evaluation.md field names).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageRow {
    /// Stage name (`decode`, `track`, `control`, `mapping`, `annotate`, `jpeg`, `total`).
    pub stage: String,
    /// Median time per frame, ms.
    pub p50_ms: f64,
    /// 95th percentile, ms.
    pub p95_ms: f64,
    /// 99th percentile, ms.
    pub p99_ms: f64,
}

impl StageRow {
    /// The p50/p95/p99 of `samples_ms` (any order; NaNs are not expected and sort last).
    /// An empty sample gives zeros, so a report always has every stage row.
    pub fn from_samples(stage: &str, samples_ms: &[f64]) -> Self {
        let mut sorted = samples_ms.to_vec();
        sorted.sort_by(f64::total_cmp);
        let at = |q| percentile(&sorted, q).unwrap_or(0.0);
        Self {
            stage: stage.to_string(),
            p50_ms: at(50.0),
            p95_ms: at(95.0),
            p99_ms: at(99.0),
        }
    }
}

/// The JSON of `pursuit bench pipeline` (evaluation.md:
/// `{"width", "frames", "stages": [{"stage", "p50_ms", "p95_ms", "p99_ms"}], "loop_fps"}`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PipelineReport {
    /// The `--width` the sequence was scaled to.
    pub width: i32,
    /// Frames timed (every frame that went through the whole loop).
    pub frames: usize,
    /// One row per stage in loop order, then `total` (the whole loop per frame).
    pub stages: Vec<StageRow>,
    /// Sustainable loop rate on one core: frames / total loop time, frames per second.
    pub loop_fps: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stage_row_sorts_its_samples() {
        let samples: Vec<f64> = (1..=100).rev().map(f64::from).collect();
        let row = StageRow::from_samples("decode", &samples);
        assert_eq!(row.stage, "decode");
        assert!((row.p50_ms - 50.5).abs() < 1e-12);
        assert!((row.p95_ms - 95.05).abs() < 1e-12);
        assert!((row.p99_ms - 99.01).abs() < 1e-12);
        assert!(row.p50_ms <= row.p95_ms && row.p95_ms <= row.p99_ms);
        let empty = StageRow::from_samples("jpeg", &[]);
        assert_eq!((empty.p50_ms, empty.p95_ms, empty.p99_ms), (0.0, 0.0, 0.0));
    }
}
