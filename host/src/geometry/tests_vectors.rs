//! Exact rays of `vectors/epipolar.json` and `vectors/trifocal.json` through both estimators of each
//! kind, with and without RANSAC.

use super::measurement::{key_curvature_m_ki, key_curvature_m_ki_eg, key_curvature_m_ki_tt};
use super::ransac::RansacOptions;
use super::test_support::{canonical_ray, eg_vectors, rays, tt_vectors};
use super::trifocal::{Trifocal, TrifocalProblem};
use super::{eg_measurement, tt_measurement, EstimatorKind, MeasurementOptions};

const KINDS: [EstimatorKind; 2] = [EstimatorKind::Planar, EstimatorKind::Full];

fn option_sets(kind: EstimatorKind) -> [MeasurementOptions; 2] {
    [
        MeasurementOptions {
            estimator: kind,
            ransac: None,
        },
        MeasurementOptions {
            estimator: kind,
            ransac: Some(RansacOptions {
                threshold_rad: 1e-6,
                seed: 5,
                ..Default::default()
            }),
        },
    ]
}

#[test]
fn epipolar_vectors() {
    let vs = eg_vectors();
    assert_eq!(vs.len(), 8);
    for kind in KINDS {
        for opts in option_sets(kind) {
            for v in &vs {
                let cur = rays(v.points.iter().map(|p| p.ray_current));
                let tgt = rays(v.points.iter().map(|p| p.ray_target));
                let eg = eg_measurement(&cur, &tgt, &opts).unwrap();
                let tol = 1e-9;
                assert!(
                    (eg.m - v.e_cx).abs() < tol,
                    "{kind:?}: e_cx {} vs {}",
                    eg.m,
                    v.e_cx
                );
                assert!((eg.e_tx - v.e_tx).abs() < tol);
                assert!((eg.psi - v.psi).abs() < tol);
                assert!((eg.phi_minus_psi - v.phi_minus_psi).abs() < tol);
                assert!(
                    (eg.f1_times_d / v.d - v.f1).abs() < tol,
                    "f1 {} vs {}",
                    eg.f1_times_d / v.d,
                    v.f1
                );
                assert!((eg.f2 - v.f2).abs() < tol);
                assert_eq!(eg.inliers, 12);
                assert!(
                    eg.conditioning.smallest_over_next < 1e-8,
                    "{:?}",
                    eg.conditioning
                );
                assert!(
                    !eg.conditioning.is_degenerate(1e-4),
                    "{:?}",
                    eg.conditioning
                );
                // The heading change current -> target (target phi = 0).
                let turn = super::measurement::key_rotation_rad(&cur, &tgt, &opts).unwrap();
                assert!(
                    (turn + v.current_pose[2]).abs() < 1e-9,
                    "{kind:?}: rotation {turn} vs {}",
                    -v.current_pose[2]
                );
                // The pose in the vectors gives the same e_tx and phi - psi (4), (6).
                let [x, y, phi] = v.current_pose;
                assert!((eg.e_tx - x / y).abs() < tol);
                assert!((eg.phi_minus_psi - (phi - eg.psi)).abs() < tol);
                // Every pair satisfies the estimated constraint.
                for (c, t) in cur.iter().zip(&tgt) {
                    assert!(super::essential::epipolar_residual_rad(&eg.essential, c, t) < 1e-9);
                }
            }
        }
    }
}

#[test]
fn trifocal_vectors() {
    let vs = tt_vectors();
    assert_eq!(vs.len(), 8);
    for kind in KINDS {
        for opts in option_sets(kind) {
            for v in &vs {
                let t1 = rays(v.points.iter().map(|p| p.ray_target));
                let t2 = rays(v.points.iter().map(|p| p.ray_previous));
                let t3 = rays(v.points.iter().map(|p| p.ray_current));
                let tt = tt_measurement(&t1, &t2, &t3, &opts).unwrap();
                let expected = Trifocal::from_array(&v.tensor_normalised_by_t232);
                for (n, (a, b)) in tt
                    .tensor
                    .elements()
                    .iter()
                    .zip(expected.elements())
                    .enumerate()
                {
                    assert!((a - b).abs() < 1e-6, "{kind:?} element {n}: {a} vs {b}");
                }
                assert!(
                    (tt.m - v.m_t221).abs() < 1e-9,
                    "{kind:?} {} vs {}",
                    tt.m,
                    v.m_t221
                );
                assert!((tt.f2 - v.f2_t223).abs() < 1e-9);
                assert!((tt.tensor.t212() - v.t212).abs() < 1e-9);
                assert_eq!(tt.inliers, 12);
                // (8) from the poses: T221 = t_x(current), T223 = t_y(current), T232 = -t_y(previous).
                let t_of = |[x, y, phi]: [f64; 3]| {
                    (
                        -x * phi.cos() - y * phi.sin(),
                        x * phi.sin() - y * phi.cos(),
                    )
                };
                let (tx_c, ty_c) = t_of(v.current_pose);
                let (tx_p, ty_p) = t_of(v.previous_key_pose);
                assert!((tt.m - tx_c / -ty_p).abs() < 1e-9);
                assert!((tt.f2 - ty_c / -ty_p).abs() < 1e-9);
                assert!((tt.tensor.t212() - (-tx_p) / -ty_p).abs() < 1e-9);
                assert!((tt.tensor.m_ki() - v.bearing_tan_of_target_from_current).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn minimal_samples_determine_the_model() {
    // The minimal sample sizes chosen for RANSAC really determine each model on exact data.
    let v = &tt_vectors()[0];
    let t1 = rays(v.points.iter().map(|p| p.ray_target));
    let t2 = rays(v.points.iter().map(|p| p.ray_previous));
    let t3 = rays(v.points.iter().map(|p| p.ray_current));
    let expected = Trifocal::from_array(&v.tensor_normalised_by_t232);
    use super::ransac::RansacProblem;
    for kind in KINDS {
        let problem = TrifocalProblem::new(kind, &t1, &t2, &t3).unwrap();
        let sample: Vec<usize> = (0..problem.min_sample()).collect();
        let fit = problem.fit(&sample).unwrap();
        let t = fit.model.normalised_by_t232().unwrap();
        for (a, b) in t.elements().iter().zip(expected.elements()) {
            assert!((a - b).abs() < 1e-6, "{kind:?}");
        }
        // One triplet fewer leaves the system under-determined: flagged.
        let fewer = problem.fit(&sample[..sample.len() - 1]).unwrap();
        assert!(
            fewer.conditioning.is_degenerate(1e-8),
            "{kind:?} {:?}",
            fewer.conditioning
        );
    }
    let e = &eg_vectors()[0];
    let cur = rays(e.points.iter().map(|p| p.ray_current));
    let tgt = rays(e.points.iter().map(|p| p.ray_target));
    for kind in KINDS {
        let problem = super::essential::EssentialProblem::new(kind, &cur, &tgt).unwrap();
        let n = problem.min_sample();
        let sample: Vec<usize> = (0..n).collect();
        let st =
            super::epipolar::EpipolarState::from_essential(&problem.fit(&sample).unwrap().model)
                .unwrap();
        assert!((st.e_cx - e.e_cx).abs() < 1e-9, "{kind:?}");
    }
}

#[test]
fn key_curvature_forms_agree() {
    // Keys on a curve: key i-2, i-1, i at poses in key i's frame; m_ki = t_x / t_y of key i seen
    // from key i-1, by the TT triplet (I_i, I_(i-2), I_(i-1)) and by the EG pair.
    let key_im1 = [0.35, -1.8, 0.25];
    let key_im2 = [1.2, -3.4, 0.45];
    let world = tt_vectors()[0]
        .points
        .iter()
        .map(|p| p.world)
        .collect::<Vec<_>>();
    let view = |pose: [f64; 3]| {
        world
            .iter()
            .map(|w| canonical_ray(pose, *w))
            .collect::<Vec<_>>()
    };
    let (ki, kim1, kim2) = (view([0.0, 0.0, 0.0]), view(key_im1), view(key_im2));
    let [x, y, phi] = key_im1;
    let expected = (-x * phi.cos() - y * phi.sin()) / (x * phi.sin() - y * phi.cos());
    for kind in KINDS {
        let opts = MeasurementOptions {
            estimator: kind,
            ransac: None,
        };
        let tt = key_curvature_m_ki_tt(&ki, &kim2, &kim1, &opts).unwrap();
        let eg = key_curvature_m_ki_eg(&kim1, &ki, &opts).unwrap();
        assert!(
            (tt - expected).abs() < 1e-9,
            "{kind:?} tt {tt} vs {expected}"
        );
        assert!(
            (eg - expected).abs() < 1e-9,
            "{kind:?} eg {eg} vs {expected}"
        );
        assert_eq!(key_curvature_m_ki(&ki, &kim1, Some(&kim2), &opts), Ok(tt));
        assert_eq!(key_curvature_m_ki(&ki, &kim1, None, &opts), Ok(eg));
    }
}
