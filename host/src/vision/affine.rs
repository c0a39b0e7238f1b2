//! Affine refinement of a tracked point (method.md §11): the window around the point in one image
//! is matched to the other image under an affine warp with a gain and an offset of the grey
//! levels, by Gauss-Newton from the Lucas-Kanade result.
//!
//! Why: the tracker's window model is a pure translation. Between two key images of a camera
//! looking forward, a wall's texture is scaled and sheared (a point 1.5 m ahead grows by a tenth
//! over 0.15 m), and the translational window then settles a few tenths of a pixel off, with an
//! error that follows the deformation, not the noise: the same for every frame of a segment. The
//! trifocal tensor reads the key-to-key translation, its normaliser T232, from these matches, so
//! that error becomes an error of m of the size of m itself (method.md §11). An affine window
//! follows the deformation.

use image::GrayImage;

/// Settings of the refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AffineOptions {
    /// Half the side of the square window [px] (the window is 2 h + 1 wide).
    pub half_window_px: usize,
    /// Most Gauss-Newton iterations.
    pub max_iterations: usize,
    /// Iterations stop when the position moves less than this [px].
    pub tolerance_px: f64,
    /// A refined position farther than this from the tracked one is refused [px].
    pub max_move_px: f64,
}

impl Default for AffineOptions {
    fn default() -> Self {
        AffineOptions {
            half_window_px: 12,
            max_iterations: 30,
            tolerance_px: 1e-3,
            max_move_px: 2.0,
        }
    }
}

/// Parameters: translation (2), the warp's linear part minus identity (4), gain, offset.
const PARAMS: usize = 8;

/// Bilinear sample of `image` at (x, y); `None` outside the image.
fn sample(image: &GrayImage, x: f64, y: f64) -> Option<f64> {
    let (w, h) = image.dimensions();
    if !(x >= 0.0 && y >= 0.0 && x <= f64::from(w) - 1.0 && y <= f64::from(h) - 1.0) {
        return None;
    }
    let (x0, y0) = (x.floor() as u32, y.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (x - f64::from(x0), y - f64::from(y0));
    let at = |a: u32, b: u32| f64::from(image.get_pixel(a, b)[0]);
    let top = at(x0, y0) * (1.0 - fx) + at(x1, y0) * fx;
    let bottom = at(x0, y1) * (1.0 - fx) + at(x1, y1) * fx;
    Some(top * (1.0 - fy) + bottom * fy)
}

/// Solves the symmetric positive definite system `a x = b` (Cholesky); `None` if singular.
fn solve(a: &[[f64; PARAMS]; PARAMS], b: &[f64; PARAMS]) -> Option<[f64; PARAMS]> {
    let m = nalgebra::SMatrix::<f64, PARAMS, PARAMS>::from_fn(|r, c| a[r][c]);
    let v = nalgebra::SVector::<f64, PARAMS>::from_fn(|r, _| b[r]);
    let x = m.cholesky()?.solve(&v);
    let out: [f64; PARAMS] = core::array::from_fn(|i| x[i]);
    out.iter().all(|v| v.is_finite()).then_some(out)
}

/// The position in `to` of the point `from_px` of `from`, refined from the tracked position
/// `to_px`; `None` when the window leaves an image, the system is singular, the warp folds, or
/// the result moved more than `max_move_px` from `to_px`.
pub fn refine(
    from: &GrayImage,
    to: &GrayImage,
    from_px: [f64; 2],
    to_px: [f64; 2],
    options: &AffineOptions,
) -> Option<[f64; 2]> {
    let h = options.half_window_px as i64;
    let template: Vec<(f64, f64, f64)> = (-h..=h)
        .flat_map(|v| (-h..=h).map(move |u| (u as f64, v as f64)))
        .map(|(u, v)| sample(from, from_px[0] + u, from_px[1] + v).map(|t| (u, v, t)))
        .collect::<Option<_>>()?;
    // p = (tx, ty, a00 - 1, a01, a10, a11 - 1, gain - 1, offset).
    let mut p = [to_px[0], to_px[1], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for _ in 0..options.max_iterations {
        let mut a = [[0.0; PARAMS]; PARAMS];
        let mut b = [0.0; PARAMS];
        for &(u, v, t) in &template {
            let x = p[0] + (1.0 + p[2]) * u + p[3] * v;
            let y = p[1] + p[4] * u + (1.0 + p[5]) * v;
            let c = sample(to, x, y)?;
            let gx = (sample(to, x + 0.5, y)? - sample(to, x - 0.5, y)?) * 1.0;
            let gy = (sample(to, x, y + 0.5)? - sample(to, x, y - 0.5)?) * 1.0;
            // Residual: I_to(W(x)) - ((1 + gain) I_from(x) + offset).
            let r = c - ((1.0 + p[6]) * t + p[7]);
            let j = [gx, gy, gx * u, gx * v, gy * u, gy * v, -t, -1.0];
            for (row, jr) in a.iter_mut().zip(&j) {
                for (cell, jc) in row.iter_mut().zip(&j) {
                    *cell += jr * jc;
                }
            }
            for (bi, ji) in b.iter_mut().zip(&j) {
                *bi -= ji * r;
            }
        }
        let step = solve(&a, &b)?;
        for (pi, si) in p.iter_mut().zip(&step) {
            *pi += si;
        }
        let det = (1.0 + p[2]) * (1.0 + p[5]) - p[3] * p[4];
        if !(0.3..3.0).contains(&det) {
            return None;
        }
        if step[0].hypot(step[1]) < options.tolerance_px {
            break;
        }
    }
    let moved = (p[0] - to_px[0]).hypot(p[1] - to_px[1]);
    (moved <= options.max_move_px).then_some([p[0], p[1]])
}

/// [`refine`] for matched point lists: each refined where it can be, kept where it cannot.
pub fn refine_all(
    from: &GrayImage,
    to: &GrayImage,
    from_px: &[[f64; 2]],
    to_px: &[[f64; 2]],
    options: &AffineOptions,
) -> Vec<[f64; 2]> {
    from_px
        .iter()
        .zip(to_px)
        .map(|(f, t)| refine(from, to, *f, *t, options).unwrap_or(*t))
        .collect()
}
