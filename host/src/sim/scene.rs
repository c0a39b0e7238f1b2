//! The 3D scene: a set of world points (the paper's 12 rectangle corners, or any list).

use super::error::{parse_csv_rows, SimError};
use serde::{Deserialize, Serialize};

/// A horizontal rectangle whose four corners are scene points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rectangle {
    /// Centre (x, y) [m].
    pub centre_m: [f64; 2],
    /// Side lengths along its own x and y axes [m].
    pub size_m: [f64; 2],
    /// Height above the ground [m].
    pub z_m: f64,
    /// Rotation about the vertical axis [rad].
    pub yaw_rad: f64,
}

impl Rectangle {
    /// The four corners, counter-clockwise.
    pub fn corners(&self) -> [[f64; 3]; 4] {
        let (s, c) = self.yaw_rad.sin_cos();
        let (hw, hh) = (self.size_m[0] / 2.0, self.size_m[1] / 2.0);
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(|(sx, sy)| {
            let (a, b) = (sx * hw, sy * hh);
            [
                self.centre_m[0] + c * a - s * b,
                self.centre_m[1] + s * a + c * b,
                self.z_m,
            ]
        })
    }
}

/// The paper's scene (figure 10, method.md §5): three horizontal rectangles high above the 54 m loop
/// (13.6 to 18.7 m), so that an upward-looking catadioptric camera (about 44 deg of half field along
/// the heading) sees at least 10 of the 12 corners from every pose within 1 m of the loop, headings
/// within 0.2 rad of the tangent. Their sizes and places were chosen by a seeded random search that
/// minimised the TT measurement noise (RMS of m at 1 px) under that visibility constraint.
pub fn paper_rectangles() -> [Rectangle; 3] {
    [
        Rectangle {
            centre_m: [-15.3, -7.5],
            size_m: [7.7, 11.5],
            z_m: 18.5,
            yaw_rad: 0.26,
        },
        Rectangle {
            centre_m: [-1.3, -2.2],
            size_m: [8.7, 3.3],
            z_m: 13.6,
            yaw_rad: 0.30,
        },
        Rectangle {
            centre_m: [-7.0, -1.1],
            size_m: [4.4, 9.2],
            z_m: 18.7,
            yaw_rad: 0.93,
        },
    ]
}

/// A set of world points (x, y, z) [m]; a point's index is its identity (the simulator's
/// feature matching).
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    points_m: Vec<[f64; 3]>,
}

impl Scene {
    /// A scene from explicit points (at least one, all finite).
    pub fn from_points(points_m: Vec<[f64; 3]>) -> Result<Self, SimError> {
        if points_m.is_empty() {
            return Err(SimError::Scene {
                problem: "the scene has no points".into(),
            });
        }
        if points_m.iter().flatten().any(|v| !v.is_finite()) {
            return Err(SimError::Scene {
                problem: "non-finite point coordinate".into(),
            });
        }
        Ok(Self { points_m })
    }

    /// The corners of rectangles.
    pub fn from_rectangles(rects: &[Rectangle]) -> Result<Self, SimError> {
        Self::from_points(rects.iter().flat_map(|r| r.corners()).collect())
    }

    /// Points from CSV text, one `x,y,z` per line (an optional header line is skipped);
    /// `path` names the file in errors.
    pub fn from_csv(text: &str, path: &str) -> Result<Self, SimError> {
        let rows = parse_csv_rows(text, 3, path)?;
        Self::from_points(rows.into_iter().map(|r| [r[0], r[1], r[2]]).collect())
    }

    /// The paper's 12 corners ([`paper_rectangles`]).
    pub fn paper() -> Self {
        Self {
            points_m: paper_rectangles()
                .iter()
                .flat_map(|r| r.corners())
                .collect(),
        }
    }

    /// The points [m].
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points_m
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points_m.len()
    }

    /// True when there are no points (never for a constructed scene).
    pub fn is_empty(&self) -> bool {
        self.points_m.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_scene_has_twelve_corners_of_rectangles() {
        let s = Scene::paper();
        assert_eq!(s.len(), 12);
        for r in paper_rectangles() {
            let c = r.corners();
            // Opposite sides equal, diagonals equal: a rectangle of the given size.
            let d = |a: [f64; 3], b: [f64; 3]| (a[0] - b[0]).hypot(a[1] - b[1]);
            assert!((d(c[0], c[1]) - r.size_m[0]).abs() < 1e-12);
            assert!((d(c[1], c[2]) - r.size_m[1]).abs() < 1e-12);
            assert!((d(c[0], c[2]) - d(c[1], c[3])).abs() < 1e-12);
        }
    }

    #[test]
    fn csv_scene_parses_and_rejects() {
        let s = Scene::from_csv("x,y,z\n1,2,3\n4,5,6\n", "s.csv").unwrap();
        assert_eq!(s.points(), &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert!(Scene::from_csv("1,2\n", "s.csv").is_err());
        assert!(Scene::from_csv("", "s.csv").is_err());
    }
}
