//! The range checks behind [`super::GhdConfig::validate`]: each failed check is a
//! [`GhdError::Config`] that names the field, the allowed range and the given value.
//! A sub-config names its own fields; the config that holds it prefixes the path
//! ([`GhdError::within`]), so the message reads `ghd.face.cnn.scale_factor: …`.

use std::fmt::{self, Display};

use super::GhdError;

/// An allowed range of a numeric setting. Every span fails NaN, and the unbounded
/// ones fail ±∞ as well.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Span {
    /// `[lo, hi]`.
    Closed(f64, f64),
    /// `(lo, hi]`.
    OpenClosed(f64, f64),
    /// `(lo, hi)`.
    Open(f64, f64),
    /// `> lo`, finite.
    Above(f64),
    /// `≥ lo`, finite.
    AtLeast(f64),
    /// Any finite value.
    Finite,
}

/// `[0, 1]`: a probability, a share that may be empty.
pub(crate) const UNIT: Span = Span::Closed(0.0, 1.0);
/// `(0, 1]`: a share or an overlap for which 0 means nothing.
pub(crate) const SHARE: Span = Span::OpenClosed(0.0, 1.0);
/// `> 0`, finite: a size or a spread.
pub(crate) const POSITIVE: Span = Span::Above(0.0);
/// `≥ 0`, finite: a distance that may be nil.
pub(crate) const NON_NEGATIVE: Span = Span::AtLeast(0.0);
/// Any finite value.
pub(crate) const FINITE: Span = Span::Finite;

impl Span {
    /// Whether `v` lies in the span (never for NaN).
    pub(crate) fn contains(self, v: f64) -> bool {
        match self {
            Span::Closed(lo, hi) => lo <= v && v <= hi,
            Span::OpenClosed(lo, hi) => lo < v && v <= hi,
            Span::Open(lo, hi) => lo < v && v < hi,
            Span::Above(lo) => lo < v && v.is_finite(),
            Span::AtLeast(lo) => lo <= v && v.is_finite(),
            Span::Finite => v.is_finite(),
        }
    }
}

impl Display for Span {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Span::Closed(lo, hi) => write!(f, "in [{lo}, {hi}]"),
            Span::OpenClosed(lo, hi) => write!(f, "in ({lo}, {hi}]"),
            Span::Open(lo, hi) => write!(f, "in ({lo}, {hi})"),
            Span::Above(lo) => write!(f, "> {lo} and finite"),
            Span::AtLeast(lo) => write!(f, "≥ {lo} and finite"),
            Span::Finite => write!(f, "finite"),
        }
    }
}

/// `field: must be SPAN, got V` unless `v` is in `span`.
pub(crate) fn check<T: Into<f64> + Display + Copy>(
    field: &str,
    v: T,
    span: Span,
) -> Result<(), GhdError> {
    check_what(field, "", v, span)
}

/// [`check`] with what is checked named before "must" (`thresholds: P-Net's must …`).
pub(crate) fn check_what<T: Into<f64> + Display + Copy>(
    field: &str,
    what: &str,
    v: T,
    span: Span,
) -> Result<(), GhdError> {
    if span.contains(v.into()) {
        return Ok(());
    }
    Err(GhdError::Config(format!(
        "{field}: {}must be {span}, got {v}",
        named(what)
    )))
}

/// A count that must be at least 1 (`field: must be ≥ 1, got 0`).
pub(crate) fn count(field: &str, n: usize) -> Result<(), GhdError> {
    if n >= 1 {
        return Ok(());
    }
    Err(GhdError::Config(format!("{field}: must be ≥ 1, got {n}")))
}

/// A whole number in `[lo, hi]` (`hi = i64::MAX`: `≥ lo`), with what is checked named
/// before "must" when `what` is not empty.
pub(crate) fn whole<T: Into<i64> + Display + Copy>(
    field: &str,
    what: &str,
    n: T,
    (lo, hi): (i64, i64),
) -> Result<(), GhdError> {
    if (lo..=hi).contains(&n.into()) {
        return Ok(());
    }
    let range = if hi == i64::MAX {
        format!("≥ {lo}")
    } else {
        format!("in [{lo}, {hi}]")
    };
    Err(GhdError::Config(format!(
        "{field}: {}must be {range}, got {n}",
        named(what)
    )))
}

/// `what ` before "must", or nothing.
fn named(what: &str) -> String {
    if what.is_empty() {
        String::new()
    } else {
        format!("{what} ")
    }
}

/// [`check`] of an optional setting: None passes.
pub(crate) fn check_some<T: Into<f64> + Display + Copy>(
    field: &str,
    v: Option<T>,
    span: Span,
) -> Result<(), GhdError> {
    v.map_or(Ok(()), |v| check(field, v, span))
}

/// `field: must be ORDER, got …` unless `ok` (two settings in the order the code assumes).
pub(crate) fn ordered(field: &str, ok: bool, order: &str, got: String) -> Result<(), GhdError> {
    if ok {
        return Ok(());
    }
    Err(GhdError::Config(format!(
        "{field}: must be {order}, got {got}"
    )))
}

/// Test helper: the message of a validation's error, or "" when it passed.
#[cfg(test)]
pub(crate) fn rejection(validated: Result<(), GhdError>) -> String {
    validated.err().map(|e| e.to_string()).unwrap_or_default()
}

/// Test helper: each config of `cases` fails `validate` with a message containing its text.
#[cfg(test)]
pub(crate) fn assert_each_rejected<C>(
    cases: impl IntoIterator<Item = (C, &'static str)>,
    validate: impl Fn(&C) -> Result<(), GhdError>,
) {
    for (cfg, message) in cases {
        let e = rejection(validate(&cfg));
        assert!(e.contains(message), "want {message:?}, got {e:?}");
    }
}

/// Test helper: `built` failed with [`GhdError::Config`] naming `field` first (a constructor
/// that validates before it looks for any file).
#[cfg(test)]
pub(crate) fn assert_config_error<T: fmt::Debug>(built: Result<T, GhdError>, field: &str) {
    match built {
        Err(GhdError::Config(m)) => assert!(m.starts_with(field), "{m}"),
        other => panic!("expected Config naming {field}, got {other:?}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_fail_nan_and_the_unbounded_ones_infinity() {
        for span in [
            UNIT,
            SHARE,
            POSITIVE,
            NON_NEGATIVE,
            FINITE,
            Span::Open(0.0, 1.0),
        ] {
            assert!(!span.contains(f64::NAN), "{span}");
        }
        for span in [POSITIVE, NON_NEGATIVE, FINITE] {
            assert!(!span.contains(f64::INFINITY) && !span.contains(f64::NEG_INFINITY));
        }
        assert!(FINITE.contains(-1e300) && FINITE.contains(0.0));
        assert!(UNIT.contains(0.0) && UNIT.contains(1.0) && !UNIT.contains(1.0 + 1e-12));
        assert!(!SHARE.contains(0.0) && SHARE.contains(1.0));
        let open = Span::Open(0.0, 1.0);
        assert!(!open.contains(0.0) && !open.contains(1.0) && open.contains(0.5));
        assert!(!POSITIVE.contains(0.0) && NON_NEGATIVE.contains(0.0));
    }

    #[test]
    fn a_failed_check_names_the_field_the_range_and_the_value() {
        let e = check("omega_step", 0.0f32, POSITIVE)
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("GHD config: omega_step: must be > 0 and finite, got 0")
        );
        let e = whole("models", "Relearnt iterations", 0, (1, i64::MAX))
            .err()
            .map(|e| e.within("cut").within("ghd").to_string());
        assert_eq!(
            e.as_deref(),
            Some("GHD config: ghd.cut.models: Relearnt iterations must be ≥ 1, got 0")
        );
        let e = whole("working_long_side", "", 0u32, (72, 640)).err();
        assert_eq!(
            e.map(|e| e.to_string()).as_deref(),
            Some("GHD config: working_long_side: must be in [72, 640], got 0")
        );
        assert!(count("max_people", 0).is_err() && count("max_people", 1).is_ok());
        assert!(check_some("share", None::<f64>, SHARE).is_ok());
        assert!(check_some("share", Some(f64::NAN), SHARE).is_err());
    }
}
