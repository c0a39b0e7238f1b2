//! The 12-element planar trifocal estimator (method.md §3.2), the default for ground robots.
//!
//! With all three cameras in one horizontal plane (rotations about the canonical Y axis) only 12
//! elements are non-zero: 111, 113, 131, 133, 212, 221, 223, 232, 311, 313, 331, 333. From
//! T_i = a_i b_4^T - a_4 b_i^T (cameras [A|a_4], [B|b_4], A and B rotations about Y, a_4 and b_4 with
//! no Y part): for i = 2 exactly one of j, k is 2, for i != 2 neither is. (The shorthand "an even
//! number of index 2" would also admit 122 and 322, which vanish: the list is the rule, method.md
//! §6, item 7.) The tensor is the null vector of the matching 12 columns of the incidence
//! equations of [`super::trifocal_linear`]; the other 15 elements are zero.

use super::null_space::StackedSystem;
use super::ransac::Fit;
use super::trifocal::{Trifocal, TrifocalProblem};
use super::trifocal_linear::incidence_rows;

/// Triplets needed: 3 x 4 = 12 equations for the 11 degrees of freedom of 12 elements up to scale.
pub const MIN_TRIPLETS: usize = 3;

/// Flat 0-based indices (9 (i-1) + 3 (j-1) + (k-1)) of the 12 elements planar motion leaves non-zero.
pub const PLANAR_ELEMENTS: [usize; 12] = [0, 2, 6, 8, 10, 12, 14, 16, 18, 20, 24, 26];

/// Fits the 12 planar elements to the triplets `indices`; `None` if degenerate.
pub fn fit(problem: &TrifocalProblem<'_>, indices: &[usize]) -> Option<Fit<Trifocal>> {
    let mut system = StackedSystem::<12>::new();
    for &n in indices {
        let [x1, x2, x3] = problem.triplet(n)?;
        for row in incidence_rows(x1, x2, x3) {
            system.push(&PLANAR_ELEMENTS.map(|e| row[e]));
        }
    }
    let (x, conditioning) = system.null_vector()?;
    let mut elements = [0.0; 27];
    for (&e, &value) in PLANAR_ELEMENTS.iter().zip(x.iter()) {
        elements[e] = value;
    }
    Some(Fit {
        model: Trifocal::from_elements(elements),
        conditioning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_elements_follow_the_camera_structure() {
        // 0-based digit 1 is the paper's index 2.
        let expected: Vec<usize> = (0..27)
            .filter(|n| {
                let (i, j, k) = (n / 9, (n / 3) % 3, n % 3);
                if i == 1 {
                    (j == 1) != (k == 1)
                } else {
                    j != 1 && k != 1
                }
            })
            .collect();
        assert_eq!(PLANAR_ELEMENTS.to_vec(), expected);
    }
}
