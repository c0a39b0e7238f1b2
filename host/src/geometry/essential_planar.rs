//! The planar estimator of E (method.md §3.1): for motion in the ground plane (rotation about the canonical
//! Y axis, translation in X-Z) only E12, E21, E23, E32 are non-zero, so each pair gives one equation in
//! four unknowns: X_c1 X_t2 E12 + X_c2 X_t1 E21 + X_c2 X_t3 E23 + X_c3 X_t2 E32 = 0 (1-based, from (3)).
//! E = (E12, 0, E32)^T e_y^T + e_y (E21, 0, E23) has singular values |(E12, E32)| and |(E21, E23)|,
//! so the essential constraint is enforced in closed form by scaling both pairs to unit norm.

use super::null_space::StackedSystem;
use super::ransac::Fit;
use super::Ray;
use nalgebra::Matrix3;

/// Pairs needed: 3 equations for the 3 degrees of freedom of the four elements up to scale.
pub const MIN_PAIRS: usize = 3;

/// Fits the planar E to the pairs `indices` of `current` and `target` (unit rays); `None` if degenerate.
pub fn fit(current: &[Ray], target: &[Ray], indices: &[usize]) -> Option<Fit<Matrix3<f64>>> {
    let mut system = StackedSystem::<4>::new();
    for &i in indices {
        let (c, t) = (current.get(i)?, target.get(i)?);
        system.push(&[c.x * t.y, c.y * t.x, c.y * t.z, c.z * t.y]);
    }
    let (x, conditioning) = system.null_vector()?;
    let (e12, e21, e23, e32) = (x[0], x[1], x[2], x[3]);
    let column = e12.hypot(e32);
    let row = e21.hypot(e23);
    if !(column > 1e-12 && row > 1e-12) {
        return None;
    }
    #[rustfmt::skip]
    let model = Matrix3::new(
        0.0, e12 / column, 0.0,
        e21 / row, 0.0, e23 / row,
        0.0, e32 / column, 0.0,
    );
    Some(Fit {
        model,
        conditioning,
    })
}
