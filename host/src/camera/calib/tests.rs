//! Every format parses its example (docs/calibration/) to the expected intrinsics, checked by
//! projecting a known ray, and broken files are refused with the field named.

use super::*;
use nalgebra::Vector3;

macro_rules! example {
    ($name:literal) => {
        include_str!(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../docs/calibration/",
            $name
        ))
    };
}

/// The unified model written out here on its own: m = X / (Z + xi |X|), radtan, f m + c.
fn expected_pixel(xi: f64, f: [f64; 2], c: [f64; 2], d: [f64; 4], ray: Vector3<f64>) -> [f64; 2] {
    let den = ray.z + xi * ray.norm();
    let (x, y) = (ray.x / den, ray.y / den);
    let r2 = x * x + y * y;
    let radial = 1.0 + d[0] * r2 + d[1] * r2 * r2;
    let xd = x * radial + 2.0 * d[2] * x * y + d[3] * (r2 + 2.0 * x * x);
    let yd = y * radial + d[2] * (r2 + 2.0 * y * y) + 2.0 * d[3] * x * y;
    [f[0] * xd + c[0], f[1] * yd + c[1]]
}

fn check(
    text: &str,
    name: &str,
    format: CalibFormat,
    size: [u32; 2],
    params: (f64, [f64; 2], [f64; 2], [f64; 4]),
) {
    let calib = read_str(text, name).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(calib.format, format, "{name}");
    assert_eq!(
        [calib.config.width_px, calib.config.height_px],
        size,
        "{name}"
    );
    // Built and validated as a camera; projected in its sensor frame (whatever the mounting).
    calib.camera(name).unwrap();
    let camera = calib.config.intrinsics;
    let (xi, f, c, d) = params;
    for ray in [
        Vector3::new(0.2, -0.1, 1.0),
        Vector3::new(-0.3, 0.25, 0.9),
        Vector3::new(0.0, 0.0, 1.0),
    ] {
        let got = camera
            .project(&ray)
            .unwrap_or_else(|| panic!("{name}: {ray} not projected"));
        let want = expected_pixel(xi, f, c, d, ray);
        assert!(
            (got[0] - want[0]).abs() < 1e-9 && (got[1] - want[1]).abs() < 1e-9,
            "{name}: {got:?} {want:?}"
        );
    }
}

#[test]
fn every_example_parses_to_its_intrinsics() {
    check(
        example!("kalibr-omni-camchain.yaml"),
        "kalibr-omni-camchain.yaml",
        CalibFormat::Kalibr,
        [640, 480],
        (
            1.1421,
            [803.2, 802.7],
            [320.4, 241.8],
            [-0.0231, 0.0054, 0.0011, -0.0004],
        ),
    );
    check(
        example!("kalibr-pinhole-camchain.yaml"),
        "kalibr-pinhole-camchain.yaml",
        CalibFormat::Kalibr,
        [752, 480],
        (
            0.0,
            [458.654, 457.296],
            [367.215, 248.375],
            [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05],
        ),
    );
    check(
        example!("opencv-omnidir.yml"),
        "opencv-omnidir.yml",
        CalibFormat::OpencvOmnidir,
        [1280, 960],
        (
            0.92,
            [345.2, 344.9],
            [641.1, 478.3],
            [-0.281, 0.071, 6.0e-4, -3.0e-4],
        ),
    );
    check(
        example!("camodocal-mei.yaml"),
        "camodocal-mei.yaml",
        CalibFormat::CamodocalMei,
        [752, 480],
        (
            1.7,
            [1100.5, 1101.2],
            [376.1, 240.3],
            [-0.15, 0.02, 1.0e-3, -5.0e-4],
        ),
    );
    check(
        example!("vpf-camera.toml"),
        "vpf-camera.toml",
        CalibFormat::VpfToml,
        [1024, 768],
        (
            1.0,
            [950.0, 954.0],
            [512.0, 384.0],
            [-0.01, 0.002, 0.0, 0.0],
        ),
    );
    let toml = read_str(example!("vpf-camera.toml"), "t").unwrap();
    assert_eq!(toml.config.mounting, Mounting::Up);
    // The third-party formats carry no mounting.
    let mei = read_str(example!("camodocal-mei.yaml"), "m").unwrap();
    assert_eq!(mei.config.mounting, Mounting::Forward);
}

#[test]
fn the_projects_toml_round_trips_a_camera() {
    for camera in [
        Camera::paper_paracatadioptric_6_2(),
        Camera::paper_hypercatadioptric_6_1(),
    ] {
        let text = to_toml(&camera).unwrap();
        let back = read_str(&text, "calibration.toml")
            .unwrap()
            .camera("c")
            .unwrap();
        assert_eq!(back, camera);
    }
}

/// The error of `text` (as file `f`), which must name `field`.
fn refused(text: &str, field: &str) -> String {
    let e = read_str(text, "f").unwrap_err();
    let shown = e.to_string();
    assert!(shown.starts_with("f: "), "{shown}");
    assert!(shown.contains(field), "wanted {field}: {shown}");
    shown
}

/// Broken copies of the examples: (example, text replaced, replacement, field the error names).
/// Missing fields, wrong types, wrong models, wrong counts and values out of range.
const BROKEN: &[(&str, &str, &str, &str)] = &[
    (
        "kalibr",
        "  resolution: [640, 480]\n",
        "",
        "cam0.resolution",
    ),
    ("kalibr", "[640, 480]", "[640, wide]", "cam0.resolution"),
    (
        "kalibr",
        "camera_model: omni",
        "camera_model: eucm",
        "cam0.camera_model",
    ),
    (
        "kalibr",
        "distortion_model: radtan",
        "distortion_model: equidistant",
        "cam0.distortion_model",
    ),
    ("kalibr", "[1.1421, 803.2,", "[803.2,", "cam0.intrinsics"),
    ("kalibr", "1.1421", "-1.0", "intrinsics.xi"),
    ("opencv", "xi: !!opencv-matrix", "xj: !!opencv-matrix", "xi"),
    (
        "opencv",
        "image_width: 1280",
        "image_width: big",
        "image_width",
    ),
    (
        "opencv",
        "rows: 3\n   cols: 3",
        "rows: 2\n   cols: 3",
        "camera_matrix",
    ),
    (
        "opencv",
        "[ 345.2, 0.,",
        "[ 345.2, 3.5,",
        "camera_matrix.data[1]",
    ),
    (
        "mei",
        "model_type: MEI",
        "model_type: KANNALA_BRANDT",
        "model_type",
    ),
    ("mei", "   xi: 1.7\n", "", "mirror_parameters.xi"),
    (
        "mei",
        "gamma1: 1100.5",
        "gamma1: [1100.5]",
        "projection_parameters.gamma1",
    ),
    ("mei", "gamma2: 1101.2", "gamma2: 0.0", "intrinsics.alpha_y"),
    ("toml", "xi = 1.0\n", "", "intrinsics.xi"),
    ("toml", "width_px = 1024", "width_px = \"wide\"", "width_px"),
    (
        "toml",
        "mounting = \"up\"",
        "mounting = \"sideways\"",
        "mounting",
    ),
];

#[test]
fn broken_files_are_refused_naming_the_field() {
    for &(example, from, to, field) in BROKEN {
        let text = match example {
            "kalibr" => example!("kalibr-omni-camchain.yaml"),
            "opencv" => example!("opencv-omnidir.yml"),
            "mei" => example!("camodocal-mei.yaml"),
            _ => example!("vpf-camera.toml"),
        };
        assert!(text.contains(from), "{example} has no {from:?}");
        refused(&text.replace(from, to), field);
    }
    // Not YAML at all, and a file that does not exist: the file is named.
    let e = read_str("cam0:\n  camera_model: omni\n   - [", "f").unwrap_err();
    assert!(e.to_string().starts_with("f: "), "{e}");
    let e = read(std::path::Path::new("/no/such/calib.yaml")).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("/no/such/calib.yaml: cannot be read"),
        "{e}"
    );
}

#[test]
fn opencv_headers_and_tags_are_stripped_keeping_lines() {
    let text = "%YAML:1.0\n---\nK: !!opencv-matrix\n   rows: 1\n";
    let plain = yaml::strip_opencv(text);
    assert_eq!(plain, "\n---\nK: \n   rows: 1");
    assert_eq!(plain.lines().count(), text.lines().count());
}
