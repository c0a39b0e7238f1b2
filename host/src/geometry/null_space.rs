//! The stacked linear system A x = 0 of every estimator here: its null vector and its conditioning.
//!
//! Rows are folded one at a time into an upper-triangular R with R^T R = A^T A (Givens rotations), so
//! the system never needs the full row count in memory and its singular values are those of A (no
//! squaring of the condition number as with A^T A). The null vector is the right singular vector of R
//! for its smallest singular value (SVD, as method.md §3.1 / 3.2 ask).

use nalgebra::{DMatrix, SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Largest number of SVD sweeps before giving up.
const SVD_MAX_ITERATIONS: usize = 1000;

/// Conditioning of a stacked system, from its singular values s_1 >= ... >= s_n.
///
/// A well-determined null vector has `smallest_over_next` near 0 (0 on exact data) and
/// `next_over_largest` well above the noise level. When the configuration is degenerate (a short
/// baseline for the essential matrix, say) the null space becomes two-dimensional:
/// `next_over_largest` falls towards 0 and `smallest_over_next` rises towards 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Conditioning {
    /// s_n / s_(n-1): the ratio of the two smallest singular values.
    pub smallest_over_next: f64,
    /// s_(n-1) / s_1: how far the second-smallest singular value is from zero, relative to the largest.
    pub next_over_largest: f64,
}

impl Conditioning {
    /// Whether the null vector is ill-determined: `next_over_largest` below `min_next_over_largest`
    /// (or not a number).
    pub fn is_degenerate(&self, min_next_over_largest: f64) -> bool {
        self.next_over_largest.is_nan() || self.next_over_largest < min_next_over_largest
    }
}

/// A homogeneous linear system with N unknowns, accumulated row by row.
#[derive(Debug, Clone)]
pub struct StackedSystem<const N: usize> {
    r: SMatrix<f64, N, N>,
    rows: usize,
}

impl<const N: usize> Default for StackedSystem<N> {
    fn default() -> Self {
        StackedSystem {
            r: SMatrix::zeros(),
            rows: 0,
        }
    }
}

impl<const N: usize> StackedSystem<N> {
    /// An empty system.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of rows pushed so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Appends the equation `row . x = 0`.
    pub fn push(&mut self, row: &[f64; N]) {
        let mut w = *row;
        for k in 0..N {
            let b = w[k];
            if b == 0.0 {
                continue;
            }
            let a = self.r[(k, k)];
            // Rows here have entries of order 1 (products of unit-vector components): no overflow, so
            // the plain square root (much cheaper than hypot) is safe.
            let rho = (a * a + b * b).sqrt();
            let (c, s) = (a / rho, b / rho);
            self.r[(k, k)] = rho;
            for (j, wj) in w.iter_mut().enumerate().skip(k + 1) {
                let rkj = self.r[(k, j)];
                self.r[(k, j)] = c * rkj + s * *wj;
                *wj = c * *wj - s * rkj;
            }
        }
        self.rows += 1;
    }

    /// The unit null vector (right singular vector of the smallest singular value) and the
    /// conditioning; `None` if the system is empty or non-finite, or the SVD does not converge.
    pub fn null_vector(&self) -> Option<(SVector<f64, N>, Conditioning)> {
        if self.rows == 0 || N < 2 || self.r.iter().any(|x| !x.is_finite()) {
            return None;
        }
        let r = DMatrix::from_column_slice(N, N, self.r.as_slice());
        let svd = r.try_svd_unordered(false, true, f64::EPSILON, SVD_MAX_ITERATIONS)?;
        let v_t = svd.v_t.as_ref()?;
        let s = &svd.singular_values;
        let mut order: [usize; N] = core::array::from_fn(|i| i);
        order.sort_unstable_by(|&a, &b| s[b].total_cmp(&s[a]));
        let (largest, next, smallest) = (s[order[0]], s[order[N - 2]], s[order[N - 1]]);
        if largest <= 0.0 {
            return None;
        }
        let x = SVector::<f64, N>::from_fn(|i, _| v_t[(order[N - 1], i)]);
        let conditioning = Conditioning {
            smallest_over_next: if next > 0.0 { smallest / next } else { 1.0 },
            next_over_largest: next / largest,
        };
        Some((x, conditioning))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn recovers_the_null_vector_of_a_random_system() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let truth = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(-1.0..1.0)).normalize();
        let mut sys = StackedSystem::<6>::new();
        for _ in 0..20 {
            let mut row = SVector::<f64, 6>::from_fn(|_, _| rng.random_range(-1.0..1.0));
            row -= truth * truth.dot(&row); // row . truth = 0
            sys.push(&row.into());
        }
        assert_eq!(sys.rows(), 20);
        let (x, cond) = sys.null_vector().unwrap();
        assert!((x.dot(&truth).abs() - 1.0).abs() < 1e-12);
        assert!(cond.smallest_over_next < 1e-12);
        assert!(!cond.is_degenerate(1e-3));
    }

    #[test]
    fn two_dimensional_null_space_is_degenerate() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let mut sys = StackedSystem::<5>::new();
        for _ in 0..10 {
            // Only the first three unknowns appear: a 2-D null space.
            let row = [
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                rng.random_range(-1.0..1.0),
                0.0,
                0.0,
            ];
            sys.push(&row);
        }
        let (_, cond) = sys.null_vector().unwrap();
        assert!(cond.is_degenerate(1e-6));
        assert!(StackedSystem::<5>::new().null_vector().is_none());
        let mut bad = StackedSystem::<3>::new();
        bad.push(&[f64::NAN, 1.0, 0.0]);
        assert!(bad.null_vector().is_none());
    }
}
