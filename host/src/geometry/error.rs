//! Errors of the geometry estimators.

/// Why an estimate could not be made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeometryError {
    /// Fewer correspondences than the estimator needs.
    TooFewPoints {
        /// Correspondences needed.
        needed: usize,
        /// Correspondences given.
        got: usize,
    },
    /// The views were given different numbers of rays (or pixels).
    LengthMismatch,
    /// The configuration does not determine the quantity (e.g. the normalising element T232 or the
    /// epipole's z is zero, or the stacked system has no unique null vector).
    Degenerate,
    /// RANSAC found no model supported by enough correspondences.
    NoConsensus {
        /// Inliers of the best model.
        inliers: usize,
        /// Inliers required.
        needed: usize,
    },
    /// An input or a result is NaN or infinite (or a ray has zero length).
    NonFinite,
}

impl GeometryError {
    /// [`GeometryError::TooFewPoints`] unless `got` correspondences reach the `needed` ones.
    pub(crate) fn check_count(got: usize, needed: usize) -> Result<(), GeometryError> {
        if got < needed {
            return Err(GeometryError::TooFewPoints { needed, got });
        }
        Ok(())
    }
}

impl core::fmt::Display for GeometryError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            GeometryError::TooFewPoints { needed, got } => {
                write!(f, "too few correspondences: {got} given, {needed} needed")
            }
            GeometryError::LengthMismatch => {
                write!(f, "the views have different numbers of points")
            }
            GeometryError::Degenerate => write!(f, "degenerate configuration"),
            GeometryError::NoConsensus { inliers, needed } => {
                write!(
                    f,
                    "no consensus: best model has {inliers} inliers, {needed} needed"
                )
            }
            GeometryError::NonFinite => write!(f, "non-finite input or result"),
        }
    }
}

impl std::error::Error for GeometryError {}
