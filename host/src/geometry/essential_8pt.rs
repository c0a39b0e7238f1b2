//! The linear 8-point estimator of E on unit rays (method.md §3.1): each pair gives the row
//! kron(X_c, X_t) . vec(E) = 0 of X_c^T E X_t = 0 (3); the null vector of the stacked rows, then the
//! essential singular values (1, 1, 0). Rows of unit rays have unit norm: no further conditioning needed.

use super::essential::enforce_essential;
use super::null_space::StackedSystem;
use super::ransac::Fit;
use super::Ray;
use nalgebra::Matrix3;

/// Pairs needed: 8 equations for the 8 degrees of freedom of E up to scale.
pub const MIN_PAIRS: usize = 8;

/// Fits E to the pairs `indices` of `current` and `target` (unit rays); `None` if degenerate.
pub fn fit(current: &[Ray], target: &[Ray], indices: &[usize]) -> Option<Fit<Matrix3<f64>>> {
    let mut system = StackedSystem::<9>::new();
    for &i in indices {
        let (c, t) = (current.get(i)?, target.get(i)?);
        system.push(&core::array::from_fn(|n| c[n / 3] * t[n % 3]));
    }
    let (x, conditioning) = system.null_vector()?;
    let model = enforce_essential(&Matrix3::from_row_slice(x.as_slice()))?;
    Some(Fit {
        model,
        conditioning,
    })
}
