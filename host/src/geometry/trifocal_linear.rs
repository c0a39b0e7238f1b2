//! The full 27-element linear trifocal estimator on unit rays (method.md §3.2).
//!
//! Incidence (7), [X2]x (sum_i X1^i T_i) [X3]x = 0, says l2^T (sum_i X1^i T_i) l3 = 0 for every line
//! l2 through X2 and l3 through X3 (the rows of [X]x span the plane perpendicular to X). Taking for
//! each ray an orthonormal basis of that plane gives exactly the 4 independent equations per triplet;
//! with unit rays every row has unit norm, which is the conditioning Hartley's normalisation provides
//! for pixel coordinates. The tensor is the null vector of the stacked rows (>= 7 triplets).

use super::null_space::StackedSystem;
use super::ransac::Fit;
use super::sphere::tangent_basis;
use super::trifocal::{Trifocal, TrifocalProblem};
use super::Ray;

/// Triplets needed: 7 x 4 = 28 equations for the 26 degrees of freedom of T up to scale.
pub const MIN_TRIPLETS: usize = 7;

/// The 4 incidence equations of a triplet over the 27 elements (row-major T_ijk, 0-based 9i + 3j + k).
pub fn incidence_rows(x1: &Ray, x2: &Ray, x3: &Ray) -> [[f64; 27]; 4] {
    let (u2, w2) = tangent_basis(x2);
    let (u3, w3) = tangent_basis(x3);
    let pairs = [(u2, u3), (u2, w3), (w2, u3), (w2, w3)];
    pairs.map(|(l2, l3)| core::array::from_fn(|n| x1[n / 9] * l2[(n / 3) % 3] * l3[n % 3]))
}

/// Fits all 27 elements to the triplets `indices`; `None` if degenerate.
pub fn fit(problem: &TrifocalProblem<'_>, indices: &[usize]) -> Option<Fit<Trifocal>> {
    let mut system = StackedSystem::<27>::new();
    for &n in indices {
        let [x1, x2, x3] = problem.triplet(n)?;
        for row in incidence_rows(x1, x2, x3) {
            system.push(&row);
        }
    }
    let (x, conditioning) = system.null_vector()?;
    Some(Fit {
        model: Trifocal::from_elements(x.into()),
        conditioning,
    })
}
