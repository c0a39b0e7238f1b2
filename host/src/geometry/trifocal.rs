//! The trifocal tensor in method.md §3.2's view order (view 1 = target key I_i, view 2 = previous key
//! I_(i-1), view 3 = current image), its normalisation by T232, the measurements (8), (10), the
//! key-image curvature of method.md §3.3, a point-transfer residual and the RANSAC glue.

use super::ransac::{Fit, RansacProblem};
use super::sphere::{line_angle_rad, tangent_basis};
use super::{trifocal_linear, trifocal_motion, trifocal_planar, EstimatorKind, GeometryError, Ray};
use nalgebra::Matrix3;

/// Below this |T232| relative to the tensor's norm the normalisation is refused.
const NORMALISER_MIN: f64 = 1e-12;
/// A transferred point shorter than this (relative to the contracted tensor) carries no information.
const TRANSFER_MIN: f64 = 1e-9;

/// Flat 0-based index of T_ijk given 1-based i, j, k.
const fn flat(i: usize, j: usize, k: usize) -> usize {
    9 * (i - 1) + 3 * (j - 1) + (k - 1)
}

/// A trifocal tensor T_ijk: i indexes view 1's coordinate, j view 2's, k view 3's (incidence (7)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trifocal {
    /// Row-major: element T_ijk (1-based) at 9 (i-1) + 3 (j-1) + (k-1).
    elements: [f64; 27],
}

impl Trifocal {
    /// A tensor from its 27 elements in row-major order (0-based [i][j][k] flattened).
    pub fn from_elements(elements: [f64; 27]) -> Trifocal {
        Trifocal { elements }
    }

    /// A tensor from a 0-based nested array `t[i][j][k]` (the layout of `vectors/trifocal.json`).
    pub fn from_array(t: &[[[f64; 3]; 3]; 3]) -> Trifocal {
        Trifocal {
            elements: core::array::from_fn(|n| t[n / 9][(n / 3) % 3][n % 3]),
        }
    }

    /// The elements in row-major order.
    pub fn elements(&self) -> &[f64; 27] {
        &self.elements
    }

    /// The 0-based nested array `t[i][j][k]`.
    pub fn to_array(&self) -> [[[f64; 3]; 3]; 3] {
        core::array::from_fn(|i| {
            core::array::from_fn(|j| core::array::from_fn(|k| self.elements[9 * i + 3 * j + k]))
        })
    }

    /// T_ijk with 1-based indices as in the paper; `None` unless all three are in 1..=3.
    pub fn get(&self, i: usize, j: usize, k: usize) -> Option<f64> {
        [i, j, k]
            .iter()
            .all(|n| (1..=3).contains(n))
            .then(|| self.elements[flat(i, j, k)])
    }

    /// T212 = -t_x of the previous key (8); zero on straight paths, so never a normaliser.
    pub fn t212(&self) -> f64 {
        self.elements[flat(2, 1, 2)]
    }

    /// T221 = t_x of the current camera (8).
    pub fn t221(&self) -> f64 {
        self.elements[flat(2, 2, 1)]
    }

    /// T223 = t_y of the current camera (8).
    pub fn t223(&self) -> f64 {
        self.elements[flat(2, 2, 3)]
    }

    /// T232 = -t_y of the previous key (8): the along-path key spacing, constant in a segment.
    pub fn t232(&self) -> f64 {
        self.elements[flat(2, 3, 2)]
    }

    /// Frobenius norm.
    pub fn norm(&self) -> f64 {
        self.elements.iter().map(|x| x * x).sum::<f64>().sqrt()
    }

    /// The tensor divided by T232 (method.md §3.2), which removes the estimate's scale and sign.
    pub fn normalised_by_t232(&self) -> Result<Trifocal, GeometryError> {
        let n = self.t232();
        if !n.is_finite() || self.elements.iter().any(|x| !x.is_finite()) {
            return Err(GeometryError::NonFinite);
        }
        if n.abs() <= NORMALISER_MIN * self.norm() {
            return Err(GeometryError::Degenerate);
        }
        Ok(Trifocal {
            elements: self.elements.map(|x| x / n),
        })
    }

    /// The measurement m = T221 / T232 (method.md §3.2); scale-free.
    pub fn m(&self) -> f64 {
        self.t221() / self.t232()
    }

    /// The Jacobian term f2 = T223 / T232 of (10); scale-free.
    pub fn f2(&self) -> f64 {
        self.t223() / self.t232()
    }

    /// Key-image curvature m_ki = T221 / T223 (method.md §3.3) of a key triplet (I_i, I_(i-2), I_(i-1)).
    pub fn m_ki(&self) -> f64 {
        self.t221() / self.t223()
    }

    /// The contraction sum_i X1^i T_i: a 3x3 matrix indexed (j, k).
    pub fn contract_view1(&self, x1: &Ray) -> Matrix3<f64> {
        Matrix3::from_fn(|j, k| {
            (0..3)
                .map(|i| x1[i] * self.elements[9 * i + 3 * j + k])
                .sum()
        })
    }

    /// Angular residual (radians) of a ray triplet by point transfer into view 3 alone: X1 with
    /// every line through X2 transferred to the current image, against X3 (method.md §3.2). The
    /// transfer rests on the baseline of the two key images, which every frame of a segment
    /// shares; the transfer into view 2 rests on the baseline from the current camera to the
    /// target, which vanishes at the target key image, where it sends every point to the epipole.
    pub fn transfer_to_current_residual_rad(&self, x1: &Ray, x2: &Ray, x3: &Ray) -> f64 {
        let m = self.contract_view1(x1);
        let (u2, w2) = tangent_basis(x2);
        dominant_transfer(&m.tr_mul(&u2), &m.tr_mul(&w2), m.norm())
            .map_or(f64::INFINITY, |y| line_angle_rad(&y, x3))
    }

    /// Angular residual (radians) of a ray triplet by point transfer: X1 with every line through X2
    /// transfers to view 3 (and X1 with every line through X3 to view 2); the residual is the RMS of the
    /// two angles between the transferred and the observed rays. A transfer that degenerates (the point
    /// on a baseline) is left out; if both do, the residual is infinite.
    pub fn transfer_residual_rad(&self, x1: &Ray, x2: &Ray, x3: &Ray) -> f64 {
        let m = self.contract_view1(x1);
        let scale = m.norm();
        let (u2, w2) = tangent_basis(x2);
        let (u3, w3) = tangent_basis(x3);
        // Lines l2 through X2 give points l2^T M in view 3; lines l3 through X3 give M l3 in view 2.
        let to3 = dominant_transfer(&m.tr_mul(&u2), &m.tr_mul(&w2), scale)
            .map(|y| line_angle_rad(&y, x3));
        let to2 = dominant_transfer(&(m * u3), &(m * w3), scale).map(|y| line_angle_rad(&y, x2));
        match (to2, to3) {
            (Some(a), Some(b)) => ((a * a + b * b) / 2.0).sqrt(),
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => f64::INFINITY,
        }
    }
}

/// The dominant direction of the span of `p` and `q` (each should be parallel to the transferred ray,
/// or zero for the one line that contains the baseline): the top eigenvector of their 2x2 Gram matrix.
fn dominant_transfer(p: &Ray, q: &Ray, scale: f64) -> Option<Ray> {
    let (pp, qq, pq) = (p.norm_squared(), q.norm_squared(), p.dot(q));
    let half_diff = 0.5 * (pp - qq);
    let top = 0.5 * (pp + qq) + half_diff.hypot(pq);
    // Two forms of the same eigenvector; take the better conditioned one.
    let (a, b) = if pp >= qq {
        (top - qq, pq)
    } else {
        (pq, top - pp)
    };
    let y = p * a + q * b;
    let norm = y.norm();
    (norm.is_finite() && norm > TRANSFER_MIN * scale * (a.hypot(b))).then_some(y)
}

/// Minimal number of triplets for an estimator kind.
pub fn min_triplets(kind: EstimatorKind) -> usize {
    match kind {
        EstimatorKind::Planar | EstimatorKind::PlanarLinear | EstimatorKind::PlanarMotion => {
            trifocal_planar::MIN_TRIPLETS
        }
        EstimatorKind::Full => trifocal_linear::MIN_TRIPLETS,
    }
}

/// Ray triplets (view 1, view 2, view 3) for the estimators and [`super::ransac::ransac`].
#[derive(Debug, Clone, Copy)]
pub struct TrifocalProblem<'a> {
    kind: EstimatorKind,
    views: [&'a [Ray]; 3],
}

impl<'a> TrifocalProblem<'a> {
    /// Triplets `(v1[n], v2[n], v3[n])` of unit rays in method.md §3.2's order (target key, previous key,
    /// current); errors on unequal lengths or too few triplets.
    pub fn new(
        kind: EstimatorKind,
        v1: &'a [Ray],
        v2: &'a [Ray],
        v3: &'a [Ray],
    ) -> Result<Self, GeometryError> {
        if v1.len() != v2.len() || v1.len() != v3.len() {
            return Err(GeometryError::LengthMismatch);
        }
        GeometryError::check_count(v1.len(), min_triplets(kind))?;
        Ok(TrifocalProblem {
            kind,
            views: [v1, v2, v3],
        })
    }

    /// The triplet at `n`, if any.
    pub fn triplet(&self, n: usize) -> Option<[&'a Ray; 3]> {
        Some([
            self.views[0].get(n)?,
            self.views[1].get(n)?,
            self.views[2].get(n)?,
        ])
    }

    /// Fits to all triplets (no RANSAC).
    pub fn fit_all(&self) -> Result<Fit<Trifocal>, GeometryError> {
        let all: Vec<usize> = (0..self.len()).collect();
        self.fit(&all).ok_or(GeometryError::Degenerate)
    }
}

impl RansacProblem for TrifocalProblem<'_> {
    type Model = Trifocal;
    fn len(&self) -> usize {
        self.views[0].len()
    }
    fn min_sample(&self) -> usize {
        min_triplets(self.kind)
    }
    fn fit(&self, indices: &[usize]) -> Option<Fit<Trifocal>> {
        match self.kind {
            // Minimal samples have no redundancy for the 5-parameter search to use.
            EstimatorKind::PlanarMotion if indices.len() > trifocal_planar::MIN_TRIPLETS => {
                trifocal_motion::fit(self, indices)
            }
            EstimatorKind::Planar | EstimatorKind::PlanarLinear | EstimatorKind::PlanarMotion => {
                trifocal_planar::fit(self, indices)
            }
            EstimatorKind::Full => trifocal_linear::fit(self, indices),
        }
    }
    fn residual_rad(&self, model: &Trifocal, index: usize) -> f64 {
        self.triplet(index)
            .map_or(f64::INFINITY, |[a, b, c]| match self.kind {
                // Valid up to and past the target key image (method.md §3.2).
                EstimatorKind::PlanarMotion => model.transfer_to_current_residual_rad(a, b, c),
                _ => model.transfer_residual_rad(a, b, c),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indexing_is_one_based_and_row_major() {
        let t = Trifocal::from_elements(core::array::from_fn(|n| n as f64));
        assert_eq!(t.get(1, 1, 1), Some(0.0));
        assert_eq!(t.get(2, 3, 2), Some(16.0));
        assert_eq!(t.get(3, 3, 3), Some(26.0));
        assert_eq!(t.get(0, 1, 1), None);
        assert_eq!(t.get(1, 4, 1), None);
        assert_eq!(
            (t.t212(), t.t221(), t.t223(), t.t232()),
            (10.0, 12.0, 14.0, 16.0)
        );
        assert_eq!(t.to_array()[1][2][1], 16.0);
        assert_eq!(Trifocal::from_array(&t.to_array()), t);
        let n = t.normalised_by_t232().unwrap();
        assert_eq!(n.t232(), 1.0);
        assert_eq!(
            (n.m(), n.f2(), n.m_ki()),
            (12.0 / 16.0, 14.0 / 16.0, 12.0 / 14.0)
        );
        let mut zero = [1.0; 27];
        zero[16] = 0.0;
        assert_eq!(
            Trifocal::from_elements(zero).normalised_by_t232(),
            Err(GeometryError::Degenerate)
        );
        zero[3] = f64::NAN;
        assert_eq!(
            Trifocal::from_elements(zero).normalised_by_t232(),
            Err(GeometryError::NonFinite)
        );
    }
}
