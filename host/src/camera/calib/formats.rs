//! The calibration formats: how each is recognised and mapped to a [`CameraConfig`].

use super::yaml::{parse, strip_opencv};
use super::{intrinsics, CalibError};
use crate::camera::{CameraConfig, Mounting};
use serde::Deserialize;
use std::collections::BTreeMap;

/// A calibration file's format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibFormat {
    /// Kalibr camchain YAML (`cam0: {camera_model, intrinsics, distortion_model, ...}`).
    Kalibr,
    /// OpenCV omnidir (cv::omnidir) FileStorage YAML: `camera_matrix`, `distortion_coefficients`, `xi`.
    OpencvOmnidir,
    /// camodocal / VINS YAML with `model_type: MEI`.
    CamodocalMei,
    /// The project's TOML: a scenario's `[camera]` fields (`intrinsics`, `width_px`, `height_px`, `mounting`).
    VpfToml,
}

impl CalibFormat {
    /// The format of calibration text, told by its keys.
    pub fn detect(text: &str) -> CalibFormat {
        let has_key = |key: &str| {
            text.lines().any(|l| {
                l.trim_start()
                    .strip_prefix(key)
                    .is_some_and(|rest| rest.trim_start().starts_with(':'))
            })
        };
        if has_key("model_type") {
            CalibFormat::CamodocalMei
        } else if has_key("camera_matrix") || text.contains("!!opencv-matrix") {
            CalibFormat::OpencvOmnidir
        } else if has_key("camera_model") {
            CalibFormat::Kalibr
        } else {
            CalibFormat::VpfToml
        }
    }
}

/// One camera of a Kalibr camchain (fields Kalibr writes and vpf does not use are ignored).
#[derive(Debug, Deserialize)]
struct KalibrCamera {
    camera_model: String,
    intrinsics: Vec<f64>,
    distortion_model: String,
    distortion_coeffs: Vec<f64>,
    resolution: [u32; 2],
}

/// Checks that `values` has `n` entries.
fn count(
    origin: &str,
    field: &str,
    values: &[f64],
    n: usize,
    what: &str,
) -> Result<(), CalibError> {
    if values.len() == n {
        Ok(())
    } else {
        Err(CalibError::field(
            origin,
            field,
            format!("has {} values, expected {n} ({what})", values.len()),
        ))
    }
}

/// A Kalibr camchain: its first camera (`cam0`, or the first `camN`). `omni` intrinsics are
/// `[xi, fu, fv, pu, pv]`, `pinhole` ones `[fu, fv, pu, pv]` (xi = 0); `radtan` coefficients
/// `[k1, k2, r1, r2]` (= p1, p2), or `none`.
pub(super) fn kalibr(text: &str, origin: &str) -> Result<CameraConfig, CalibError> {
    let cams: BTreeMap<String, KalibrCamera> = parse(text, origin)?;
    let Some((name, cam)) = cams.iter().find(|(n, _)| n.starts_with("cam")) else {
        return Err(CalibError::field(origin, "cam0", "is missing"));
    };
    let field = |f: &str| format!("{name}.{f}");
    let (xi, k) = match cam.camera_model.as_str() {
        "omni" => {
            count(
                origin,
                &field("intrinsics"),
                &cam.intrinsics,
                5,
                "xi, fu, fv, pu, pv",
            )?;
            (cam.intrinsics[0], &cam.intrinsics[1..])
        }
        "pinhole" => {
            count(
                origin,
                &field("intrinsics"),
                &cam.intrinsics,
                4,
                "fu, fv, pu, pv",
            )?;
            (0.0, &cam.intrinsics[..])
        }
        other => {
            return Err(CalibError::field(
                origin,
                &field("camera_model"),
                format!("= {other:?} is not supported (omni or pinhole)"),
            ))
        }
    };
    let radtan = match cam.distortion_model.as_str() {
        "radtan" => {
            let d = &cam.distortion_coeffs;
            count(origin, &field("distortion_coeffs"), d, 4, "k1, k2, r1, r2")?;
            [d[0], d[1], d[2], d[3]]
        }
        "none" => [0.0; 4],
        other => {
            return Err(CalibError::field(
                origin,
                &field("distortion_model"),
                format!("= {other:?} is not supported (radtan or none)"),
            ))
        }
    };
    Ok(CameraConfig {
        intrinsics: intrinsics([k[0], k[1]], [k[2], k[3]], xi, radtan),
        width_px: cam.resolution[0],
        height_px: cam.resolution[1],
        mounting: Mounting::Forward,
    })
}

/// An OpenCV matrix as FileStorage writes it (after the tag is stripped).
#[derive(Debug, Deserialize)]
struct OpencvMatrix {
    rows: usize,
    cols: usize,
    data: Vec<f64>,
}

/// A scalar written plainly or as a 1x1 matrix.
#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum ScalarOrMatrix {
    Scalar(f64),
    Matrix(OpencvMatrix),
}

#[derive(Debug, Deserialize)]
struct OpencvOmnidir {
    image_width: u32,
    image_height: u32,
    camera_matrix: OpencvMatrix,
    distortion_coefficients: OpencvMatrix,
    xi: ScalarOrMatrix,
}

/// Largest skew (camera_matrix[0][1]) accepted, relative to fx: the unified model has none.
const MAX_SKEW_OVER_FX: f64 = 1e-3;

/// Checks an OpenCV matrix's shape and returns its data.
fn matrix<'a>(
    origin: &str,
    field: &str,
    m: &'a OpencvMatrix,
    shapes: &[(usize, usize)],
) -> Result<&'a [f64], CalibError> {
    if !shapes.contains(&(m.rows, m.cols)) {
        return Err(CalibError::field(
            origin,
            field,
            format!(
                "is {}x{}, expected {:?} (rows x cols)",
                m.rows, m.cols, shapes
            ),
        ));
    }
    if m.data.len() != m.rows * m.cols {
        return Err(CalibError::field(
            origin,
            &format!("{field}.data"),
            format!("has {} values for {}x{}", m.data.len(), m.rows, m.cols),
        ));
    }
    Ok(&m.data)
}

/// OpenCV omnidir: K = [fx s cx; 0 fy cy; 0 0 1], D = [k1 k2 p1 p2], xi.
pub(super) fn opencv_omnidir(text: &str, origin: &str) -> Result<CameraConfig, CalibError> {
    let c: OpencvOmnidir = parse(&strip_opencv(text), origin)?;
    let k = matrix(origin, "camera_matrix", &c.camera_matrix, &[(3, 3)])?;
    let d = matrix(
        origin,
        "distortion_coefficients",
        &c.distortion_coefficients,
        &[(1, 4), (4, 1)],
    )?;
    if k[1].abs() > MAX_SKEW_OVER_FX * k[0].abs() {
        return Err(CalibError::field(
            origin,
            "camera_matrix.data[1]",
            format!(
                "= {} (skew) is not supported: the unified model has no skew",
                k[1]
            ),
        ));
    }
    let xi = match &c.xi {
        ScalarOrMatrix::Scalar(x) => *x,
        ScalarOrMatrix::Matrix(m) => matrix(origin, "xi", m, &[(1, 1)])?[0],
    };
    Ok(CameraConfig {
        intrinsics: intrinsics([k[0], k[4]], [k[2], k[5]], xi, [d[0], d[1], d[2], d[3]]),
        width_px: c.image_width,
        height_px: c.image_height,
        mounting: Mounting::Forward,
    })
}

#[derive(Debug, Deserialize)]
struct Mirror {
    xi: f64,
}

#[derive(Debug, Deserialize)]
struct MeiDistortion {
    k1: f64,
    k2: f64,
    p1: f64,
    p2: f64,
}

#[derive(Debug, Deserialize)]
struct MeiProjection {
    gamma1: f64,
    gamma2: f64,
    u0: f64,
    v0: f64,
}

#[derive(Debug, Deserialize)]
struct CamodocalMei {
    model_type: String,
    image_width: u32,
    image_height: u32,
    mirror_parameters: Mirror,
    distortion_parameters: MeiDistortion,
    projection_parameters: MeiProjection,
}

/// camodocal / VINS MEI: gamma1, gamma2 are the focal lengths, u0, v0 the principal point.
pub(super) fn camodocal_mei(text: &str, origin: &str) -> Result<CameraConfig, CalibError> {
    let c: CamodocalMei = parse(&strip_opencv(text), origin)?;
    if c.model_type != "MEI" {
        return Err(CalibError::field(
            origin,
            "model_type",
            format!("= {:?} is not supported (MEI)", c.model_type),
        ));
    }
    let (p, d) = (&c.projection_parameters, &c.distortion_parameters);
    Ok(CameraConfig {
        intrinsics: intrinsics(
            [p.gamma1, p.gamma2],
            [p.u0, p.v0],
            c.mirror_parameters.xi,
            [d.k1, d.k2, d.p1, d.p2],
        ),
        width_px: c.image_width,
        height_px: c.image_height,
        mounting: Mounting::Forward,
    })
}

/// The project's TOML: `width_px`, `height_px`, `mounting` and `[intrinsics]` (`alpha_x`,
/// `alpha_y`, `u0`, `v0`, `xi`, optional `distortion = {k1, k2, p1, p2}`), as a scenario's
/// `[camera]`; `mounting` is required.
pub(super) fn vpf_toml(text: &str, origin: &str) -> Result<CameraConfig, CalibError> {
    let deserializer = toml::Deserializer::parse(text).map_err(|e| CalibError::Syntax {
        file: origin.into(),
        problem: e.message().lines().collect::<Vec<_>>().join(" "),
    })?;
    serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let field = e.path().to_string();
        let message = e.inner().message().to_string();
        if let Some(name) = message
            .split_once("missing field `")
            .and_then(|(_, rest)| rest.split('`').next())
        {
            let full = if field == "." {
                name.to_string()
            } else {
                format!("{field}.{name}")
            };
            return CalibError::field(origin, &full, "is missing");
        }
        CalibError::field(origin, &field, message)
    })
}
