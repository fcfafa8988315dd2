//! Summary statistics shared by the harnesses: means of the per-image, per-sequence and
//! per-frame scores, the spread over tracker start boxes (evaluation.md §2.1) and the
//! percentiles of the speed figures.

/// The mean of `v`; `None` for an empty slice (no score rather than a made-up 0).
///
/// ```
/// use pursuit_lab::stats::mean;
/// assert_eq!(mean(&[1.0, 2.0, 6.0]), Some(3.0));
/// assert_eq!(mean(&[]), None);
/// ```
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The sample standard deviation of `v` (divided by n − 1: the values are a sample of the
/// starts or runs one could have made); `None` for fewer than two values.
///
/// ```
/// use pursuit_lab::stats::sample_std;
/// assert_eq!(sample_std(&[2.0, 4.0]), Some(2f64.sqrt()));
/// assert_eq!(sample_std(&[5.0]), None);
/// ```
pub fn sample_std(v: &[f64]) -> Option<f64> {
    if v.len() < 2 {
        return None;
    }
    let m = mean(v)?;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    Some(var.sqrt())
}

/// The `q`-th percentile (`q` in [0, 100]) of `sorted` (ascending), by linear
/// interpolation between the two closest ranks (rank = q/100 · (n − 1), the
/// NumPy default), so p50 of an even count is the mean of the middle pair.
/// `None` for an empty slice or a `q` outside [0, 100].
pub fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() || !(0.0..=100.0).contains(&q) {
        return None;
    }
    let rank = q / 100.0 * (sorted.len() - 1) as f64;
    let (lo, hi) = (rank.floor() as usize, rank.ceil() as usize);
    let frac = rank - lo as f64;
    Some(sorted[lo] + (sorted[hi] - sorted[lo]) * frac)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentile_interpolates_between_ranks() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 0.0), Some(1.0));
        assert_eq!(percentile(&v, 100.0), Some(4.0));
        assert_eq!(percentile(&v, 50.0), Some(2.5));
        // rank 0.95 · 3 = 2.85 → 3 + 0.85 · (4 − 3)
        let p95 = percentile(&v, 95.0).unwrap();
        assert!((p95 - 3.85).abs() < 1e-12, "{p95}");
    }

    #[test]
    fn percentile_of_one_sample_and_bad_input() {
        assert_eq!(percentile(&[7.0], 99.0), Some(7.0));
        assert_eq!(percentile(&[], 50.0), None);
        assert_eq!(percentile(&[1.0], 101.0), None);
        assert_eq!(percentile(&[1.0], -1.0), None);
    }

    #[test]
    fn the_spread_of_equal_values_is_zero_and_grows_with_their_distance() {
        assert_eq!(sample_std(&[0.3, 0.3, 0.3]), Some(0.0));
        let near = sample_std(&[0.30, 0.32]).unwrap();
        let far = sample_std(&[0.20, 0.42]).unwrap();
        assert!(near < far, "{near} vs {far}");
    }
}
