//! The planar-motion trifocal estimator (method.md §3.2): the tensor of three cameras that turn
//! about the canonical Y axis and move in the X-Z plane, fitted with its 5 degrees of freedom.
//!
//! With view 1 at the origin, X2 = A X1 + a4 and X3 = B X1 + b4 for rotations A, B about Y by the
//! headings theta2, theta3 of views 2 and 3, and translations a4 = (t_x1, 0, t_y1),
//! b4 = (t_x2, 0, t_y2). The tensor is T_ijk = A_ji b4_k - a4_j B_ki: linear in
//! p = (a4_x, a4_z, b4_x, b4_z) for fixed headings. Its 12 non-zero elements are L(theta) p, so
//! the algebraic cost of the incidence equations (7) over all triplets is p^T L^T N L p with N
//! the normal matrix of the 12-element system of [`super::trifocal_planar`]: for given headings
//! the best p is the eigenvector of the smallest eigenvalue of the 4x4 matrix L^T N L, and the
//! headings are those that minimise that eigenvalue (a 2-parameter Newton search).
//!
//! Why: the 12-element linear estimator has 11 free parameters for these 5. Its elements with
//! index i = 2 (T212, T221, T223, T232, the ones m and f2 are read from) enter (7) only through
//! the vertical component of the view-1 ray, which is small for a camera looking forward at
//! points near the horizon: there they rest on a few ill-conditioned equations and a fraction
//! of a pixel of tracking error moves m by as much as m itself. Here the translations are shared
//! by all 12 elements, so the horizontal bearings, which a forward camera measures best,
//! determine them.

use super::null_space::Conditioning;
use super::parallax::derotated_median_parallax_rad;
use super::ransac::Fit;
use super::trifocal::{Trifocal, TrifocalProblem};
use super::trifocal_linear::incidence_rows;
use super::trifocal_planar::{self, PLANAR_ELEMENTS};
use super::Ray;
use nalgebra::{Matrix2, Matrix4, SMatrix, Vector2, Vector3, Vector4};

/// Newton steps of the heading search from each start.
const MAX_STEPS: usize = 40;
/// Step of the finite differences of the gradient [rad].
const DIFF_RAD: f64 = 1e-6;
/// Largest heading step of one Newton iteration [rad].
const MAX_STEP_RAD: f64 = 0.1;
/// Newton steps shorter than this are taken without the cost check [rad].
const POLISH_RAD: f64 = 1e-6;
/// The search stops when a step is shorter than this [rad].
const TOLERANCE_RAD: f64 = 1e-10;

/// Weight of the key pair's epipolar equation against a triplet's 4 incidence equations. It
/// matters only where those lose rank (the current camera at the target key); at 1 it moved the
/// forward camera's RMS m error in `vpf bench accuracy` from 0.0199 to 0.0226, at 0.1 to 0.0205.
const KEY_PAIR_WEIGHT: f64 = 0.1;

/// The 12 x 12 normal matrix of the incidence equations (7) over the planar elements.
type Normal = SMatrix<f64, 12, 12>;
/// L(theta): the 12 planar elements as a linear map of p = (a4_x, a4_z, b4_x, b4_z).
type Structure = SMatrix<f64, 12, 4>;

/// Rotation about the canonical Y axis by `theta` (the heading change of a view), row-major.
fn rotation(theta: f64) -> [[f64; 3]; 3] {
    let (s, c) = theta.sin_cos();
    [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]
}

/// Derivative of [`rotation`] by its angle.
fn rotation_derivative(theta: f64) -> [[f64; 3]; 3] {
    let (s, c) = theta.sin_cos();
    [[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]]
}

/// The map from p to the 12 planar elements for given matrices in place of A and B (either may
/// be left out: its terms are then zero, which gives the derivatives by one heading).
fn structure_of(a: Option<&[[f64; 3]; 3]>, b: Option<&[[f64; 3]; 3]>) -> Structure {
    let mut l = Structure::zeros();
    for (row, &e) in PLANAR_ELEMENTS.iter().enumerate() {
        let (i, j, k) = (e / 9, (e / 3) % 3, e % 3);
        // A_ji b4_k: b4 = (p2, 0, p3).
        if let Some(a) = a {
            match k {
                0 => l[(row, 2)] += a[j][i],
                2 => l[(row, 3)] += a[j][i],
                _ => {}
            }
        }
        // -a4_j B_ki: a4 = (p0, 0, p1).
        if let Some(b) = b {
            match j {
                0 => l[(row, 0)] -= b[k][i],
                2 => l[(row, 1)] -= b[k][i],
                _ => {}
            }
        }
    }
    l
}

/// L(theta2, theta3): column q holds the derivative of the 12 planar elements by p_q.
fn structure(theta2: f64, theta3: f64) -> Structure {
    structure_of(Some(&rotation(theta2)), Some(&rotation(theta3)))
}

/// The tensor's 27 elements from the headings and p.
pub fn tensor_of_motion(theta2: f64, theta3: f64, p: &Vector4<f64>) -> Trifocal {
    let t = structure(theta2, theta3) * p;
    let mut elements = [0.0; 27];
    for (&e, &value) in PLANAR_ELEMENTS.iter().zip(t.iter()) {
        elements[e] = value;
    }
    Trifocal::from_elements(elements)
}

/// The epipolar constraint of the two key images (views 1 and 2, method.md §3.2):
/// x2 . (a4 x A x1) = 0, linear in a4 = (p0, 0, p1) for a given heading theta2. With
/// A x1 = c (x, 0, z) + s (z, 0, -x) + (0, y, 0) for (c, s) = (cos, sin) theta2, its row
/// g(theta2) = c g_c + s g_s + g_0 over (p0, p1), and the sum of g g^T over the pairs is kept as
/// the nine 2 x 2 blocks of the products of g_c, g_s, g_0.
#[derive(Clone, Copy, Debug, Default)]
struct KeyPairEpipolar {
    blocks: [[Matrix2<f64>; 3]; 3],
}

impl KeyPairEpipolar {
    /// Adds the pair (x1, x2) of the two key images.
    fn push(&mut self, x1: &Ray, x2: &Ray) {
        let (x, y, z) = (x1[0], x1[1], x1[2]);
        let g = [
            Vector3::new(x, 0.0, z),
            Vector3::new(z, 0.0, -x),
            Vector3::new(0.0, y, 0.0),
        ]
        .map(|d| {
            let c = x2.cross(&d);
            Vector2::new(c[0], c[2])
        });
        for (a, ga) in g.iter().enumerate() {
            for (b, gb) in g.iter().enumerate() {
                self.blocks[a][b] += ga * gb.transpose();
            }
        }
    }

    /// The sum of g g^T at heading `theta2` (`derivative`: its derivative by theta2).
    fn at(&self, theta2: f64, derivative: bool) -> Matrix2<f64> {
        let (s, c) = theta2.sin_cos();
        let w = [c, s, 1.0];
        let dw = [-s, c, 0.0];
        let mut out = Matrix2::zeros();
        for a in 0..3 {
            for b in 0..3 {
                let k = if derivative {
                    dw[a] * w[b] + w[a] * dw[b]
                } else {
                    w[a] * w[b]
                };
                out += self.blocks[a][b] * (k * KEY_PAIR_WEIGHT);
            }
        }
        out
    }
}

/// The normal equations of one fit: the incidence equations (7) over the planar elements and
/// the key pair's epipolar constraint.
#[derive(Clone, Copy, Debug)]
struct Normals {
    incidence: Normal,
    key_pair: KeyPairEpipolar,
}

/// The reduced 4 x 4 system at the headings.
fn reduced(normal: &Normals, theta: [f64; 2]) -> Matrix4<f64> {
    let l = structure(theta[0], theta[1]);
    let mut m = l.transpose() * normal.incidence * l;
    let g = normal.key_pair.at(theta[0], false);
    for r in 0..2 {
        for c in 0..2 {
            m[(r, c)] += g[(r, c)];
        }
    }
    m
}

/// Eigenvalues (increasing) and the eigenvector of the smallest one of a symmetric 4 x 4 matrix.
fn smallest_eigen(m: &Matrix4<f64>) -> Option<(Vector4<f64>, Vector4<f64>)> {
    let eig = m.symmetric_eigen();
    let mut order = [0usize, 1, 2, 3];
    order.sort_unstable_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]));
    let values = Vector4::from_fn(|r, _| eig.eigenvalues[order[r]]);
    values
        .iter()
        .all(|v| v.is_finite())
        .then(|| (values, eig.eigenvectors.column(order[0]).into_owned()))
}

/// The cost at the headings: the smallest eigenvalue of the reduced system.
fn cost(normal: &Normals, theta: [f64; 2]) -> f64 {
    smallest_eigen(&reduced(normal, theta)).map_or(f64::INFINITY, |(v, _)| v[0])
}

/// The cost's gradient by the headings: for the unit eigenvector v of the smallest eigenvalue,
/// d lambda / d theta_q = 2 (dL_q v)^T N (L v).
fn gradient(normal: &Normals, theta: [f64; 2]) -> Option<[f64; 2]> {
    let l = structure(theta[0], theta[1]);
    let (_, v) = smallest_eigen(&reduced(normal, theta))?;
    let nlv = normal.incidence * (l * v);
    let d2 = structure_of(Some(&rotation_derivative(theta[0])), None);
    let d3 = structure_of(None, Some(&rotation_derivative(theta[1])));
    let a4 = Vector2::new(v[0], v[1]);
    let key_pair = (a4.transpose() * normal.key_pair.at(theta[0], true) * a4)[0];
    Some([
        2.0 * (d2 * v).dot(&nlv) + key_pair,
        2.0 * (d3 * v).dot(&nlv),
    ])
}

/// Newton search of the headings from `start` (exact gradient, Hessian by differences of the
/// gradient, backtracking on the cost); returns the headings and their cost.
fn search(normal: &Normals, start: [f64; 2]) -> ([f64; 2], f64) {
    let mut theta = start;
    let mut f = cost(normal, theta);
    let h = DIFF_RAD;
    for _ in 0..MAX_STEPS {
        let Some(g) = gradient(normal, theta) else {
            break;
        };
        let column = |q: usize| {
            let (mut up, mut down) = (theta, theta);
            up[q] += h;
            down[q] -= h;
            gradient(normal, up)
                .zip(gradient(normal, down))
                .map(|(a, b)| [(a[0] - b[0]) / (2.0 * h), (a[1] - b[1]) / (2.0 * h)])
        };
        let (Some(c0), Some(c1)) = (column(0), column(1)) else {
            break;
        };
        let (h00, h11, h01) = (c0[0], c1[1], 0.5 * (c0[1] + c1[0]));
        let det = h00 * h11 - h01 * h01;
        let mut step = if h00 > 0.0 && det > 0.0 {
            [
                -(h11 * g[0] - h01 * g[1]) / det,
                -(h00 * g[1] - h01 * g[0]) / det,
            ]
        } else {
            // Not convex here: a gradient step of the largest allowed length.
            let n = g[0].hypot(g[1]);
            if n == 0.0 || !n.is_finite() {
                break;
            }
            [-MAX_STEP_RAD * g[0] / n, -MAX_STEP_RAD * g[1] / n]
        };
        let len = step[0].hypot(step[1]);
        if !len.is_finite() {
            break;
        }
        if len > MAX_STEP_RAD {
            step = [step[0] * MAX_STEP_RAD / len, step[1] * MAX_STEP_RAD / len];
        }
        // Near the minimum the cost (a squared residual) no longer resolves the step, while the
        // gradient still does: a short Newton step is taken as it is.
        let len = step[0].hypot(step[1]);
        if len < POLISH_RAD {
            theta = [theta[0] + step[0], theta[1] + step[1]];
            f = cost(normal, theta);
            if len < TOLERANCE_RAD {
                break;
            }
            continue;
        }
        // Backtracking: halve the step until the cost does not rise.
        let mut accepted = false;
        for _ in 0..30 {
            let next = [theta[0] + step[0], theta[1] + step[1]];
            let f_next = cost(normal, next);
            if f_next <= f {
                theta = next;
                f = f_next;
                accepted = true;
                break;
            }
            step = [0.5 * step[0], 0.5 * step[1]];
        }
        if !accepted {
            break;
        }
    }
    (theta, f)
}

/// Headings of views 2 and 3 read from a tensor of the 12-element form: T_2 gives a4 and b4, and
/// with them the 8 other elements are linear in (cos, sin) of both headings (least squares).
fn headings_of_linear_tensor(t: &Trifocal) -> Option<[f64; 2]> {
    let e = t.elements();
    let (a4, b4) = ([-e[10], 0.0, -e[16]], [e[12], 0.0, e[14]]);
    // Unknowns (c2, s2, c3, s3); T_ijk = A_ji b4_k - a4_j B_ki for i, j, k in {0, 2}.
    let mut ata = Matrix4::<f64>::zeros();
    let mut atb = Vector4::<f64>::zeros();
    for i in [0usize, 2] {
        for j in [0usize, 2] {
            for k in [0usize, 2] {
                // A_ji: (j, i) = (0,0) c, (0,2) s, (2,0) -s, (2,2) c.
                let mut row = Vector4::<f64>::zeros();
                let (ci, si) = match (j, i) {
                    (0, 0) | (2, 2) => (1.0, 0.0),
                    (0, 2) => (0.0, 1.0),
                    _ => (0.0, -1.0),
                };
                row[0] += ci * b4[k];
                row[1] += si * b4[k];
                let (cb, sb) = match (k, i) {
                    (0, 0) | (2, 2) => (1.0, 0.0),
                    (0, 2) => (0.0, 1.0),
                    _ => (0.0, -1.0),
                };
                row[2] -= cb * a4[j];
                row[3] -= sb * a4[j];
                let value = e[9 * i + 3 * j + k];
                ata += row * row.transpose();
                atb += row * value;
            }
        }
    }
    let x = ata.try_inverse()? * atb;
    let out = [x[1].atan2(x[0]), x[3].atan2(x[2])];
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// Fits the planar-motion tensor to the triplets `indices`; `None` if degenerate.
pub fn fit(problem: &TrifocalProblem<'_>, indices: &[usize]) -> Option<Fit<Trifocal>> {
    let mut normal = Normals {
        incidence: Normal::zeros(),
        key_pair: KeyPairEpipolar::default(),
    };
    let (mut v1, mut v2, mut v3) = (Vec::new(), Vec::new(), Vec::new());
    for &n in indices {
        let [x1, x2, x3] = problem.triplet(n)?;
        for row in incidence_rows(x1, x2, x3) {
            let r = SMatrix::<f64, 12, 1>::from_fn(|q, _| row[PLANAR_ELEMENTS[q]]);
            normal.incidence += r * r.transpose();
        }
        normal.key_pair.push(x1, x2);
        v1.push(*x1);
        v2.push(*x2);
        v3.push(*x3);
    }
    if normal.incidence.iter().any(|x| !x.is_finite()) {
        return None;
    }
    // Starts: the headings of the 12-element fit, and those of the best rotations between the
    // views (biased by the translation, but near the answer for short moves).
    let mut starts: Vec<[f64; 2]> = Vec::with_capacity(3);
    if let Some(linear) = trifocal_planar::fit(problem, indices) {
        starts.extend(headings_of_linear_tensor(&linear.model));
    }
    let rotation_of = |to: &[Ray]| derotated_median_parallax_rad(to, &v1).map(|(t, _)| t);
    if let (Some(t2), Some(t3)) = (rotation_of(&v2), rotation_of(&v3)) {
        starts.push([t2, t3]);
    }
    starts.push([0.0, 0.0]);
    let (theta, _) = starts
        .iter()
        .map(|s| search(&normal, *s))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let (values, p) = smallest_eigen(&reduced(&normal, theta))?;
    let largest = values[3];
    if largest.is_nan() || largest <= 0.0 {
        return None;
    }
    let conditioning = Conditioning {
        smallest_over_next: if values[1] > 0.0 {
            (values[0].max(0.0) / values[1]).sqrt()
        } else {
            1.0
        },
        next_over_largest: (values[1].max(0.0) / largest).sqrt(),
    };
    Some(Fit {
        model: tensor_of_motion(theta[0], theta[1], &p),
        conditioning,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::test_support::tt_vectors;

    #[test]
    fn the_motion_form_reproduces_the_reference_tensors() {
        for v in tt_vectors() {
            let [xp, yp, php] = v.previous_key_pose;
            let [xc, yc, phc] = v.current_pose;
            let t = |x: f64, y: f64, ph: f64| {
                (-x * ph.cos() - y * ph.sin(), x * ph.sin() - y * ph.cos())
            };
            let (a, b) = (t(xp, yp, php), t(xc, yc, phc));
            let p = Vector4::new(a.0, a.1, b.0, b.1);
            let tensor = tensor_of_motion(php, phc, &p)
                .normalised_by_t232()
                .unwrap()
                .to_array();
            for (got, want) in tensor
                .iter()
                .flatten()
                .flatten()
                .zip(v.tensor_normalised_by_t232.iter().flatten().flatten())
            {
                assert!((got - want).abs() < 1e-9, "{got} vs {want}");
            }
        }
    }
}
