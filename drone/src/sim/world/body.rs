//! The golden-ratio body model of drone.md §4.0 (H_T = person height).

/// Golden ratio φ.
const PHI: f64 = 1.618_033_988_749_895;

/// Feet-to-waist share of the height: 2φ/(3φ+1) ≈ 0.553 (drone.md §4.0).
pub fn waist() -> f64 {
    2.0 * PHI / (3.0 * PHI + 1.0)
}

/// Upper-body share of the height: φ/(3φ+1) ≈ 0.276 (drone.md §4.0).
pub fn upper_body() -> f64 {
    PHI / (3.0 * PHI + 1.0)
}

/// The upper-body band as fractions of the height measured from the head top
/// (top, bottom) ≈ (0.171, 0.447).
pub fn upper_band_from_top() -> (f64, f64) {
    let shoulders = waist() + upper_body();
    (1.0 - shoulders, 1.0 - waist())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_spec_figures() {
        assert!((waist() - 0.553).abs() < 5e-4);
        assert!((upper_body() - 0.276).abs() < 5e-4);
        // Centre of the upper body at (5/2)·φ/(3φ+1) ≈ 0.691 H.
        assert!((waist() + upper_body() / 2.0 - 0.691).abs() < 5e-4);
        let (a, b) = upper_band_from_top();
        assert!((a - 0.171).abs() < 1e-3 && (b - 0.447).abs() < 1e-3);
    }
}
