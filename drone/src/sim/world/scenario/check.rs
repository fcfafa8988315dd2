//! Small validators shared by the scenario sections; each error names its field.

use super::WorldError;

/// The value is a finite number.
pub fn finite(field: &str, v: f64) -> Result<(), WorldError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(WorldError::invalid(
            field,
            format!("must be a finite number, got {v}"),
        ))
    }
}

/// The value is finite and ≥ 0.
pub fn non_negative(field: &str, v: f64) -> Result<(), WorldError> {
    finite(field, v)?;
    if v >= 0.0 {
        Ok(())
    } else {
        Err(WorldError::invalid(field, format!("must be ≥ 0, got {v}")))
    }
}

/// The value is finite and > 0.
pub fn positive(field: &str, v: f64) -> Result<(), WorldError> {
    finite(field, v)?;
    if v > 0.0 {
        Ok(())
    } else {
        Err(WorldError::invalid(field, format!("must be > 0, got {v}")))
    }
}

/// The value lies in [lo, hi].
pub fn in_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), WorldError> {
    finite(field, v)?;
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(WorldError::invalid(
            field,
            format!("must be in [{lo}, {hi}], got {v}"),
        ))
    }
}

/// A percentage in [0, 100].
pub fn percent(field: &str, v: f64) -> Result<(), WorldError> {
    in_range(field, v, 0.0, 100.0)
}
