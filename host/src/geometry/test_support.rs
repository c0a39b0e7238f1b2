//! Test helpers: the reference vectors and a planar scene generator.

use super::Ray;
use serde::Deserialize;

/// Reads `tests/data/vectors/<name>` (the reference vectors kept in the repository).
pub fn vectors<T: for<'de> Deserialize<'de>>(name: &str) -> T {
    let path = format!(
        "{}/../tests/data/vectors/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// One point of `epipolar.json`.
#[derive(Deserialize, Clone)]
pub struct EgPoint {
    pub world: [f64; 3],
    pub ray_current: [f64; 3],
    pub ray_target: [f64; 3],
}

/// One entry of `epipolar.json`.
#[derive(Deserialize, Clone)]
pub struct EgVector {
    pub current_pose: [f64; 3],
    pub target_pose: [f64; 3],
    pub e_cx: f64,
    pub e_tx: f64,
    pub psi: f64,
    pub phi_minus_psi: f64,
    pub d: f64,
    pub f1: f64,
    pub f2: f64,
    pub points: Vec<EgPoint>,
}

/// One point of `trifocal.json`.
#[derive(Deserialize, Clone)]
pub struct TtPoint {
    pub world: [f64; 3],
    pub ray_target: [f64; 3],
    pub ray_previous: [f64; 3],
    pub ray_current: [f64; 3],
}

/// One entry of `trifocal.json`.
#[derive(Deserialize, Clone)]
pub struct TtVector {
    pub previous_key_pose: [f64; 3],
    pub current_pose: [f64; 3],
    pub target_pose: [f64; 3],
    pub tensor_normalised_by_t232: [[[f64; 3]; 3]; 3],
    #[serde(rename = "m_T221")]
    pub m_t221: f64,
    #[serde(rename = "f2_T223")]
    pub f2_t223: f64,
    #[serde(rename = "T212")]
    pub t212: f64,
    pub bearing_tan_of_target_from_current: f64,
    pub points: Vec<TtPoint>,
}

/// `epipolar.json`.
pub fn eg_vectors() -> Vec<EgVector> {
    vectors("epipolar.json")
}

/// `trifocal.json` (its tensor key is spelled with upper-case T232 in the file).
pub fn tt_vectors() -> Vec<TtVector> {
    let raw: Vec<serde_json::Value> = vectors("trifocal.json");
    raw.into_iter()
        .map(|mut v| {
            if let Some(obj) = v.as_object_mut() {
                if let Some(t) = obj.remove("tensor_normalised_by_T232") {
                    obj.insert("tensor_normalised_by_t232".into(), t);
                }
            }
            serde_json::from_value(v).expect("trifocal.json entry parses")
        })
        .collect()
}

/// Converts `[f64; 3]`s to rays.
pub fn rays(v: impl IntoIterator<Item = [f64; 3]>) -> Vec<Ray> {
    v.into_iter().map(Ray::from).collect()
}

/// The canonical-frame unit ray (X lateral right, Y down, Z forward) from a camera at pose
/// (x, y, phi) (world plane, camera at height 0) to a world point (method.md §1;
/// `tests/data/vectors/README.md`).
pub fn canonical_ray(pose: [f64; 3], world: [f64; 3]) -> Ray {
    let [x, y, phi] = pose;
    let (dx, dy, dz) = (world[0] - x, world[1] - y, world[2]);
    let lateral = dx * phi.cos() + dy * phi.sin();
    let forward = -dx * phi.sin() + dy * phi.cos();
    Ray::new(lateral, -dz, forward).normalize()
}

#[test]
fn canonical_ray_reproduces_the_vectors() {
    for v in tt_vectors() {
        for p in &v.points {
            for (pose, ray) in [
                (v.target_pose, p.ray_target),
                (v.previous_key_pose, p.ray_previous),
                (v.current_pose, p.ray_current),
            ] {
                assert!((canonical_ray(pose, p.world) - Ray::from(ray)).norm() < 1e-12);
            }
        }
    }
    for v in eg_vectors() {
        for p in &v.points {
            assert!(
                (canonical_ray(v.current_pose, p.world) - Ray::from(p.ray_current)).norm() < 1e-12
            );
            assert!(
                (canonical_ray(v.target_pose, p.world) - Ray::from(p.ray_target)).norm() < 1e-12
            );
        }
    }
}
