//! Range checks shared by the sections: each names the file and the field it refuses.

use crate::sim::error::SimError;

/// `v` must be finite and > 0.
pub fn positive(origin: &str, field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SimError::field(origin, field, format!("= {v} must be > 0")))
    }
}

/// `v` must be finite and >= 0.
pub fn non_negative(origin: &str, field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SimError::field(
            origin,
            field,
            format!("= {v} must be >= 0"),
        ))
    }
}

/// `v` must be finite.
pub fn finite(origin: &str, field: &str, v: f64) -> Result<(), SimError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(SimError::field(
            origin,
            field,
            format!("= {v} must be finite"),
        ))
    }
}

/// `v` must lie in [0, 1].
pub fn probability(origin: &str, field: &str, v: f64) -> Result<(), SimError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(SimError::field(
            origin,
            field,
            format!("= {v} must be in [0, 1]"),
        ))
    }
}

/// Fails naming the keys when more than one of the alternatives of `section` is given.
pub fn at_most_one(
    origin: &str,
    section: &str,
    alternatives: &[(&str, bool)],
) -> Result<(), SimError> {
    if alternatives.iter().filter(|(_, given)| *given).count() > 1 {
        let names: Vec<String> = alternatives.iter().map(|(n, _)| format!("`{n}`")).collect();
        return Err(SimError::field(
            origin,
            section,
            format!(": give only one of {}", names.join(", ")),
        ));
    }
    Ok(())
}
