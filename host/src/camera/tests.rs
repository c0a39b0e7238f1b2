//! Tests of the camera model against the reference vectors, its validity region and its presets.

use super::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

#[derive(Deserialize)]
struct VectorParams {
    ax: f64,
    ay: f64,
    u0: f64,
    v0: f64,
    xi: f64,
}

#[derive(Deserialize)]
struct CameraVector {
    camera: String,
    params: VectorParams,
    pixel: [f64; 2],
    sphere: [f64; 3],
}

fn camera_vectors() -> Vec<CameraVector> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/vectors/unified_camera.json"
    );
    let text = std::fs::read_to_string(path).expect("vectors/unified_camera.json is readable");
    serde_json::from_str(&text).expect("unified_camera.json parses")
}

#[test]
fn reference_vectors_both_ways() {
    let vectors = camera_vectors();
    assert_eq!(vectors.len(), 24);
    let mut kinds = std::collections::BTreeSet::new();
    for v in &vectors {
        let p = &v.params;
        let intr = CameraIntrinsics::new(p.ax, p.ay, p.u0, p.v0, p.xi);
        intr.validate().unwrap();
        let expected_kind = match v.camera.as_str() {
            "perspective" => CameraKind::Perspective,
            "hypercatadioptric" => CameraKind::Hypercatadioptric,
            "paracatadioptric" => CameraKind::Paracatadioptric,
            "fisheye" => CameraKind::Fisheye,
            other => panic!("unknown camera {other}"),
        };
        assert_eq!(intr.kind(), expected_kind);
        kinds.insert(v.camera.clone());
        let sphere = Vector3::from(v.sphere);
        let px = intr.project(&sphere).expect("reference ray projects");
        assert!(
            (px[0] - v.pixel[0]).abs() < 1e-9 && (px[1] - v.pixel[1]).abs() < 1e-9,
            "{px:?} vs {:?}",
            v.pixel
        );
        // Projection takes rays of any length.
        let px_scaled = intr.project(&(sphere * 3.7)).unwrap();
        assert!((px_scaled[0] - px[0]).abs() < 1e-9);
        let ray = intr.lift(v.pixel).expect("reference pixel lifts");
        assert!(
            (ray - sphere).norm() < 1e-9,
            "{} {ray:?} vs {sphere:?}",
            v.camera
        );
        assert!((ray.norm() - 1.0).abs() < 1e-12);
    }
    assert_eq!(kinds.len(), 4);
}

#[test]
fn validity_region() {
    let persp = CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.0);
    assert!(
        persp.project(&Vector3::new(0.1, 0.0, -1.0)).is_none(),
        "behind a pinhole"
    );
    assert!(
        persp.project(&Vector3::new(1.0, 0.0, 0.0)).is_none(),
        "at 90 degrees"
    );
    let hyper = CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.9662);
    assert!(hyper.project(&Vector3::new(0.5, 0.0, -0.5)).is_some()); // z = -0.707 > -0.9662
    assert!(hyper.project(&Vector3::new(0.1, 0.0, -1.0)).is_none()); // z = -0.995
    let fish = CameraIntrinsics::new(300.0, 300.0, 320.0, 240.0, 1.6);
    assert!(fish.project(&Vector3::new(1.0, 0.0, -0.5)).is_some()); // z = -0.447 > -0.625
    assert!(fish.project(&Vector3::new(1.0, 0.0, -1.0)).is_none()); // z = -0.707
    assert!(persp.project(&Vector3::zeros()).is_none());
    assert!(persp.project(&Vector3::new(f64::NAN, 0.0, 1.0)).is_none());
    // Fisheye: far normalised points have a negative square root (1 + (1 - xi^2) r^2 < 0).
    assert!(fish.lift([320.0 + 300.0 * 1.0, 240.0]).is_none());
    assert!(fish.lift([320.0 + 300.0 * 0.5, 240.0]).is_some());
    assert!(persp.lift([f64::INFINITY, 0.0]).is_none());
}

fn random_valid_ray(
    rng: &mut ChaCha8Rng,
    intr: &CameraIntrinsics,
    max_angle_rad: f64,
) -> Vector3<f64> {
    loop {
        let theta = rng.random_range(0.0..max_angle_rad);
        let az = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let ray = Vector3::new(theta.sin() * az.cos(), theta.sin() * az.sin(), theta.cos());
        if intr.is_valid_unit_ray(&ray) {
            return ray;
        }
    }
}

#[test]
fn distortion_round_trips() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let dist = RadTan {
        k1: -0.28,
        k2: 0.07,
        p1: 1.8e-4,
        p2: -2.3e-4,
    };
    for (xi, max_angle) in [(0.0, 0.9), (0.9662, 1.6), (1.0, 1.6), (1.6, 1.9)] {
        let mut intr = CameraIntrinsics::new(500.0, 505.0, 320.0, 240.0, xi);
        intr.distortion = Some(dist);
        intr.validate().unwrap();
        let mut checked = 0;
        for _ in 0..500 {
            let ray = random_valid_ray(&mut rng, &intr, max_angle);
            // Keep to the region where this radial polynomial is monotone (|m| < 1).
            let m = ray.xy().norm() / (ray.z + xi);
            if m > 1.0 {
                continue;
            }
            let px = intr.project(&ray).unwrap();
            let back = intr.lift(px).expect("distorted pixel lifts");
            assert!(
                (back - ray).norm() < 1e-9,
                "xi {xi}: {ray:?} -> {px:?} -> {back:?}"
            );
            checked += 1;
        }
        assert!(checked > 200);
        // Distortion really moved the pixels.
        let undist = CameraIntrinsics {
            distortion: None,
            ..intr
        };
        let ray = Vector3::new(0.3, 0.2, 1.0).normalize();
        let a = intr.project(&ray).unwrap();
        let b = undist.project(&ray).unwrap();
        assert!(
            (a[0] - b[0]).hypot(a[1] - b[1]) > 0.1,
            "xi {xi}: {a:?} vs {b:?}"
        );
    }
}

#[test]
fn undistort_inverts_distort() {
    let dist = RadTan {
        k1: 0.1,
        k2: -0.02,
        p1: 1e-3,
        p2: 2e-3,
    };
    for m in [[0.0, 0.0], [0.3, -0.2], [-0.6, 0.5], [0.9, 0.1]] {
        let back = dist.undistort(dist.distort(m)).unwrap();
        assert!((back[0] - m[0]).abs() < 1e-12 && (back[1] - m[1]).abs() < 1e-12);
    }
    assert!(dist.undistort([f64::NAN, 0.0]).is_none());
}

#[test]
fn mounting_up_maps_sensor_axes() {
    let r = Mounting::Up.rotation().unwrap();
    // canonical = (x_s, -z_s, y_s): sensor z (up) is canonical -Y (up), sensor y is forward.
    assert_eq!(
        r * Vector3::new(0.0, 0.0, 1.0),
        Vector3::new(0.0, -1.0, 0.0)
    );
    assert_eq!(r * Vector3::new(0.0, 1.0, 0.0), Vector3::new(0.0, 0.0, 1.0));
    assert_eq!(r * Vector3::new(1.0, 0.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
    let bad = Mounting::Matrix {
        rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]],
    };
    assert_eq!(bad.rotation(), Err(CameraError::NotARotation));
}

#[test]
fn paper_cameras_and_image_bounds() {
    let cam = Camera::paper_paracatadioptric_6_2();
    let same = Camera::paracatadioptric_up(
        CameraIntrinsics::new(950.0, 954.0, 512.0, 384.0, 1.0),
        1024,
        768,
    );
    assert_eq!(Ok(cam), same);
    let hyper = Camera::hypercatadioptric_up(
        CameraIntrinsics::new(742.0, 745.0, 400.0, 300.0, 0.9662),
        800,
        600,
    );
    assert_eq!(Ok(Camera::paper_hypercatadioptric_6_1()), hyper);
    // Straight up (canonical -Y) lands on the principal point.
    let up = cam.project(&Vector3::new(0.0, -1.0, 0.0)).unwrap();
    assert!((up[0] - 512.0).abs() < 1e-12 && (up[1] - 384.0).abs() < 1e-12);
    // A point ahead and above, at 60 degrees elevation, is in the image, in front of the centre (+y_s).
    let ahead = Vector3::new(0.0, -(60f64.to_radians().sin()), 60f64.to_radians().cos());
    let px = cam.project(&ahead).unwrap();
    assert!(px[1] > 384.0);
    let back = cam.lift(px).unwrap();
    assert!((back - ahead).norm() < 1e-12);
    // The horizon is valid for the model but outside a 1024x768 image.
    assert!(cam
        .intrinsics()
        .project(&(cam.r_mount().transpose() * Vector3::z()))
        .is_some());
    assert!(cam.project(&Vector3::z()).is_none());
    assert!(cam.lift([-1.0, 10.0]).is_none());
    assert!(cam.lift([1024.0, 10.0]).is_none());
}

#[test]
fn kind_constructors_check_xi() {
    let intr = CameraIntrinsics::new(300.0, 300.0, 320.0, 240.0, 1.6);
    assert!(Camera::fisheye_forward(intr, 640, 480).is_ok());
    assert!(matches!(
        Camera::perspective_forward(intr, 640, 480),
        Err(CameraError::XiMismatch { .. })
    ));
    assert!(matches!(
        Camera::paracatadioptric_up(intr, 640, 480),
        Err(CameraError::XiMismatch { .. })
    ));
    assert_eq!(
        Camera::fisheye_forward(intr, 0, 480),
        Err(CameraError::EmptyImage { field: "width_px" })
    );
    let bad = CameraIntrinsics {
        alpha_x: -1.0,
        ..intr
    };
    assert_eq!(
        Camera::fisheye_forward(bad, 640, 480),
        Err(CameraError::NonPositiveFocal {
            field: "intrinsics.alpha_x",
            value: -1.0
        })
    );
    assert_eq!(
        CameraError::NonPositiveFocal {
            field: "intrinsics.alpha_x",
            value: -1.0
        }
        .to_string(),
        "camera intrinsics.alpha_x = -1 must be > 0"
    );
    let nan = CameraIntrinsics {
        distortion: Some(RadTan {
            k1: f64::NAN,
            k2: 0.0,
            p1: 0.0,
            p2: 0.0,
        }),
        ..intr
    };
    assert_eq!(
        nan.validate(),
        Err(CameraError::NonFinite {
            field: "intrinsics.distortion.k1"
        })
    );
}

#[test]
fn config_round_trips_through_toml() {
    let cfg = CameraConfig {
        intrinsics: CameraIntrinsics {
            distortion: Some(RadTan {
                k1: -0.1,
                k2: 0.01,
                p1: 0.0,
                p2: 1e-4,
            }),
            ..CameraIntrinsics::new(950.0, 954.0, 512.0, 384.0, 1.0)
        },
        width_px: 1024,
        height_px: 768,
        mounting: Mounting::Up,
    };
    let text = toml::to_string(&cfg).unwrap();
    let back: CameraConfig = toml::from_str(&text).unwrap();
    assert_eq!(back, cfg);
    let minimal: CameraConfig = toml::from_str(
        "width_px = 640\nheight_px = 480\nmounting = \"forward\"\n[intrinsics]\nalpha_x = 300.0\nalpha_y = 300.0\nu0 = 320.0\nv0 = 240.0\nxi = 1.6\n",
    )
    .unwrap();
    assert_eq!(minimal.intrinsics.distortion, None);
    assert!(Camera::from_config(&minimal).is_ok());
}
