//! The face confidence curve of the case model (vision.md §2.2) and its inverse: how a
//! Haar count or a CNN's probability becomes the confidence the cases weigh. Apart from the
//! case model and the face detectors so that both can use it without importing each other.

/// The face confidence curve of §2.2: √(x/(4c)) below the cut-off c, else
/// √(¼ − √(c/(16x))) + ½ (continuous at x = c with value ½, → 1 as x grows).
pub fn confidence_curve(x: f64, cut: f64) -> f64 {
    if x <= 0.0 || cut <= 0.0 {
        return 0.0;
    }
    if x < cut {
        (x / (4.0 * cut)).sqrt()
    } else {
        (0.25 - (cut / (16.0 * x)).sqrt()).max(0.0).sqrt() + 0.5
    }
}

/// The confidence `x` at which [`confidence_curve`]`(x, cut)` is `p`: how a
/// detector that scores faces as probabilities (MTCNN) enters the case model
/// so that a lone face's probability is its score. `p` is clamped to [0, 0.9999].
pub fn confidence_for(p: f64, cut: f64) -> f64 {
    let p = p.clamp(0.0, 0.9999);
    if p <= 0.5 {
        4.0 * cut * p * p
    } else {
        let d = 0.25 - (p - 0.5) * (p - 0.5);
        cut / (16.0 * d * d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confidence_for_inverts_the_curve() {
        for p in [0.0, 0.1, 0.25, 0.5, 0.7, 0.9, 0.99, 0.9999] {
            let x = confidence_for(p, 24.0);
            assert!((confidence_curve(x, 24.0) - p).abs() < 1e-9, "{p} -> {x}");
        }
        assert_eq!(confidence_for(2.0, 8.0), confidence_for(0.9999, 8.0));
    }

    #[test]
    fn confidence_curve_is_continuous_and_bounded() {
        assert_eq!(confidence_curve(0.0, 8.0), 0.0);
        assert!((confidence_curve(8.0, 8.0) - 0.5).abs() < 1e-12);
        assert!((confidence_curve(7.999_999, 8.0) - 0.5).abs() < 1e-6);
        assert!((confidence_curve(2.0, 8.0) - 0.25).abs() < 1e-12);
        assert!(confidence_curve(1e9, 8.0) < 1.0);
        assert!(confidence_curve(1e9, 8.0) > 0.99);
    }
}
