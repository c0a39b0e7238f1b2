//! Translation parallax between two views: how far a pair of images is from a pure rotation.
//!
//! Epipolar geometry needs a baseline: when the current camera is close to the target key image
//! (short baseline) the matched rays differ by a rotation plus pixel noise, and an essential
//! matrix fitted to them describes the noise, with no loss of conditioning to warn of it
//! (method.md §3.1, "Conditioning"). The test used here is the one monocular SLAM systems use to
//! refuse a two-view initialisation with too little parallax: remove the best rotation about the
//! vertical axis (planar motion, method.md §1) and look at what is left.
//!
//! Best rotation (a one-parameter Procrustes problem): maximising sum_i c_i . R_y(theta) t_i over
//! theta gives theta = atan2(B, A) with A = sum_i (c_x t_x + c_z t_z)_i and
//! B = sum_i (c_x t_z - c_z t_x)_i, where R_y(theta) t = (t_x cos + t_z sin, t_y,
//! -t_x sin + t_z cos). The parallax of a pair is then the angle between c_i and R_y(theta) t_i;
//! the test takes their median, which outliers barely move.

use super::Ray;

/// The best rotation about the canonical Y axis taking the `target` rays onto the `current`
/// rays, and the median angle [rad] left between the pairs after it. `None` for no pairs, pairs
/// of unequal length or non-finite rays.
pub fn derotated_median_parallax_rad(current: &[Ray], target: &[Ray]) -> Option<(f64, f64)> {
    if current.is_empty() || current.len() != target.len() {
        return None;
    }
    let (mut a, mut b) = (0.0, 0.0);
    for (c, t) in current.iter().zip(target) {
        a += c.x * t.x + c.z * t.z;
        b += c.x * t.z - c.z * t.x;
    }
    let theta = b.atan2(a);
    let (s, co) = theta.sin_cos();
    let mut angles: Vec<f64> = current
        .iter()
        .zip(target)
        .map(|(c, t)| {
            let turned = Ray::new(t.x * co + t.z * s, t.y, -t.x * s + t.z * co);
            angle_between(c, &turned)
        })
        .collect();
    if angles.iter().any(|v| !v.is_finite()) {
        return None;
    }
    angles.sort_by(f64::total_cmp);
    let n = angles.len();
    let median = if n % 2 == 1 {
        angles[n / 2]
    } else {
        0.5 * (angles[n / 2 - 1] + angles[n / 2])
    };
    Some((theta, median))
}

/// Angle between two rays of any length [rad], accurate at small angles (atan2 of the cross and
/// dot products, not acos of the dot).
fn angle_between(a: &Ray, b: &Ray) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rays() -> Vec<Ray> {
        (0..12)
            .map(|i| {
                let a = f64::from(i) * 0.5;
                Ray::new(
                    3.0 * a.cos(),
                    -2.0 - 0.3 * f64::from(i % 3),
                    3.0 * a.sin() + 1.0,
                )
                .normalize()
            })
            .collect()
    }

    fn turn(r: &Ray, theta: f64) -> Ray {
        let (s, c) = theta.sin_cos();
        Ray::new(r.x * c + r.z * s, r.y, -r.x * s + r.z * c)
    }

    #[test]
    fn a_pure_rotation_leaves_no_parallax_and_is_recovered() {
        let target = rays();
        let current: Vec<Ray> = target.iter().map(|t| turn(t, 0.3)).collect();
        let (theta, parallax) = derotated_median_parallax_rad(&current, &target).unwrap();
        assert!((theta - 0.3).abs() < 1e-12, "{theta}");
        assert!(parallax < 1e-12, "{parallax}");
    }

    #[test]
    fn a_translation_leaves_parallax_that_grows_with_the_baseline() {
        // Points 2-3 m away: a 0.1 m step sideways moves their rays by a few hundredths of a radian.
        let points: Vec<Ray> = rays().iter().map(|r| r * 2.5).collect();
        let parallax_at = |baseline_m: f64| {
            let current: Vec<Ray> = points
                .iter()
                .map(|p| turn(&(p - Ray::new(baseline_m, 0.0, 0.0)), 0.2).normalize())
                .collect();
            let target: Vec<Ray> = points.iter().map(|p| p.normalize()).collect();
            derotated_median_parallax_rad(&current, &target).unwrap().1
        };
        let (short, long) = (parallax_at(0.01), parallax_at(0.1));
        assert!(short > 1e-4 && short < 0.01, "{short}");
        assert!(long > 5.0 * short, "{short} {long}");
    }

    #[test]
    fn no_pairs_or_unequal_lengths_give_no_answer() {
        assert!(derotated_median_parallax_rad(&[], &[]).is_none());
        let r = rays();
        assert!(derotated_median_parallax_rad(&r[..3], &r[..4]).is_none());
    }
}
