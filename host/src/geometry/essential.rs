//! What the two essential-matrix estimators share: the essential singular-value constraint, the
//! angular residual of X_c^T E X_t = 0 (3), and the RANSAC glue.

use super::ransac::{Fit, RansacProblem};
use super::{essential_8pt, essential_planar, EstimatorKind, GeometryError, Ray};
use nalgebra::{Matrix3, Vector3};

/// The nearest matrix with singular values (1, 1, 0): U diag(1, 1, 0) V^T. `None` if the SVD fails or
/// the input is non-finite or (numerically) rank < 2.
pub fn enforce_essential(e: &Matrix3<f64>) -> Option<Matrix3<f64>> {
    if e.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let svd = e.try_svd(true, true, f64::EPSILON, 200)?;
    let (u, v_t) = (svd.u?, svd.v_t?);
    let s = svd.singular_values; // sorted descending by try_svd
    if s[1].is_nan() || s[1] <= 1e-12 * s[0] {
        return None;
    }
    Some(u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.0)) * v_t)
}

/// First-order angular distance (radians) of a ray pair from X_c^T E X_t = 0: the algebraic error
/// divided by the norm of its gradient in the tangent planes of both rays (Sampson's error on the
/// sphere). Unit rays expected.
pub fn epipolar_residual_rad(e: &Matrix3<f64>, current: &Ray, target: &Ray) -> f64 {
    let e_t = e * target; // normal of the epipolar plane in the current view
    let et_c = e.tr_mul(current); // E^T X_c, the plane in the target view
    let algebraic = current.dot(&e_t);
    let g_c = e_t - current * algebraic;
    let g_t = et_c - target * algebraic;
    let grad = (g_c.norm_squared() + g_t.norm_squared()).sqrt();
    if grad > 0.0 {
        algebraic.abs() / grad
    } else if algebraic == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

/// Minimal number of pairs for an estimator kind.
pub fn min_pairs(kind: EstimatorKind) -> usize {
    match kind {
        EstimatorKind::Planar | EstimatorKind::PlanarLinear | EstimatorKind::PlanarMotion => {
            essential_planar::MIN_PAIRS
        }
        EstimatorKind::Full => essential_8pt::MIN_PAIRS,
    }
}

/// Estimates E from the pairs `indices` with the chosen estimator.
pub fn fit_essential(
    kind: EstimatorKind,
    current: &[Ray],
    target: &[Ray],
    indices: &[usize],
) -> Option<Fit<Matrix3<f64>>> {
    match kind {
        EstimatorKind::Planar | EstimatorKind::PlanarLinear | EstimatorKind::PlanarMotion => {
            essential_planar::fit(current, target, indices)
        }
        EstimatorKind::Full => essential_8pt::fit(current, target, indices),
    }
}

/// Estimates E from all pairs (no RANSAC). Unit rays expected.
pub fn estimate_essential(
    kind: EstimatorKind,
    current: &[Ray],
    target: &[Ray],
) -> Result<Fit<Matrix3<f64>>, GeometryError> {
    let problem = EssentialProblem::new(kind, current, target)?;
    let all: Vec<usize> = (0..current.len()).collect();
    problem.fit(&all).ok_or(GeometryError::Degenerate)
}

/// Ray pairs (current, target) for [`super::ransac::ransac`].
#[derive(Debug, Clone, Copy)]
pub struct EssentialProblem<'a> {
    kind: EstimatorKind,
    current: &'a [Ray],
    target: &'a [Ray],
}

impl<'a> EssentialProblem<'a> {
    /// Pairs `current[i] <-> target[i]` (unit rays); errors on unequal lengths or too few pairs.
    pub fn new(
        kind: EstimatorKind,
        current: &'a [Ray],
        target: &'a [Ray],
    ) -> Result<Self, GeometryError> {
        if current.len() != target.len() {
            return Err(GeometryError::LengthMismatch);
        }
        GeometryError::check_count(current.len(), min_pairs(kind))?;
        Ok(EssentialProblem {
            kind,
            current,
            target,
        })
    }
}

impl RansacProblem for EssentialProblem<'_> {
    type Model = Matrix3<f64>;
    fn len(&self) -> usize {
        self.current.len()
    }
    fn min_sample(&self) -> usize {
        min_pairs(self.kind)
    }
    fn fit(&self, indices: &[usize]) -> Option<Fit<Matrix3<f64>>> {
        fit_essential(self.kind, self.current, self.target, indices)
    }
    fn residual_rad(&self, model: &Matrix3<f64>, index: usize) -> f64 {
        epipolar_residual_rad(model, &self.current[index], &self.target[index])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enforcement_gives_unit_equal_singular_values() {
        let e = Matrix3::new(0.1, -2.0, 0.3, 1.5, 0.2, -0.7, 0.05, 0.9, 0.01);
        let s = enforce_essential(&e).unwrap().singular_values();
        let mut s: Vec<f64> = s.iter().copied().collect();
        s.sort_by(f64::total_cmp);
        assert!(s[0].abs() < 1e-12 && (s[1] - 1.0).abs() < 1e-12 && (s[2] - 1.0).abs() < 1e-12);
        assert!(enforce_essential(&Matrix3::from_element(f64::NAN)).is_none());
        assert!(enforce_essential(&(Vector3::x() * Vector3::y().transpose())).is_none());
    }

    #[test]
    fn residual_is_the_angle_off_the_epipolar_plane() {
        // Pure translation along x: E = [t]x, epipolar planes contain the x axis.
        let t = Vector3::new(1.0, 0.0, 0.0);
        let e = t.cross_matrix();
        let target = Vector3::new(0.0, 0.0, 1.0);
        assert!(epipolar_residual_rad(&e, &target, &target) < 1e-15);
        // Tilt the current ray by delta out of its epipolar plane. The gradient has unit norm in each
        // view and Sampson's error spreads the correction over both, so the distance is delta / sqrt(2).
        let delta: f64 = 1e-4;
        let current = Vector3::new(0.0, delta.sin(), delta.cos());
        let r = epipolar_residual_rad(&e, &current, &target);
        assert!((r - delta / 2f64.sqrt()).abs() < 1e-9, "{r}");
    }
}
