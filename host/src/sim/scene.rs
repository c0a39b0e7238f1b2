//! The 3D scene: a set of world points (the paper's 12 rectangle corners, or any list), or a
//! field of points generated where the camera looks, for long routes.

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

/// A field of points over the whole plane for routes of any length: one point in each square cell
/// of side `spacing_m`, at a uniformly drawn place in the cell and a uniformly drawn height in
/// [`z_min_m`, `z_max_m`]. Each cell's point follows from the seed and the cell alone (a hash), so
/// the field is generated where the camera looks, frame by frame, and never stored: host memory
/// does not grow with the route.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointField {
    /// Side of a cell, one point per cell [m] (> 0; 4 m gives 0.0625 points per m^2).
    pub spacing_m: f64,
    /// Lowest point height above the ground [m].
    pub z_min_m: f64,
    /// Highest point height above the ground [m] (>= `z_min_m`).
    pub z_max_m: f64,
    /// Points farther than this horizontally from the camera are not projected [m] (> 0; it only
    /// saves work: choose it beyond what the camera's field of view reaches at `z_max_m`).
    #[serde(default = "default_view_radius_m")]
    pub view_radius_m: f64,
    /// Seed of the field (the same field whatever the run's seed).
    #[serde(default)]
    pub seed: u64,
}

fn default_view_radius_m() -> f64 {
    50.0
}

/// Cell coordinates are offset by this much so that they pack into a point identity.
const CELL_OFFSET: i64 = 1 << 20;

impl PointField {
    /// Checks the values; `problem` tells what is wrong.
    pub fn check(&self) -> Result<(), SimError> {
        let problem = if !(self.spacing_m.is_finite() && self.spacing_m >= 0.1) {
            "spacing_m must be >= 0.1 m"
        } else if !(self.z_min_m.is_finite() && self.z_max_m.is_finite()) {
            "z_min_m and z_max_m must be finite"
        } else if self.z_max_m < self.z_min_m {
            "z_max_m must be >= z_min_m"
        } else if !(self.view_radius_m.is_finite() && self.view_radius_m > 0.0) {
            "view_radius_m must be > 0"
        } else if self.view_radius_m / self.spacing_m > 2000.0 {
            "view_radius_m / spacing_m must be <= 2000 (points projected per frame)"
        } else {
            return Ok(());
        };
        Err(SimError::Scene {
            problem: problem.into(),
        })
    }

    /// The point of cell (cx, cy) and its identity.
    pub fn point_of_cell(&self, cx: i64, cy: i64) -> (u64, [f64; 3]) {
        let id = (((cx + CELL_OFFSET) as u64) << 21) | ((cy + CELL_OFFSET) as u64);
        let mut state = self.seed ^ id.wrapping_mul(0x9E37_79B9_7F4A_7C15);
        let mut unit = || (splitmix64(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        let (u, v, w) = (unit(), unit(), unit());
        let point = [
            (cx as f64 + u) * self.spacing_m,
            (cy as f64 + v) * self.spacing_m,
            self.z_min_m + w * (self.z_max_m - self.z_min_m),
        ];
        (id, point)
    }

    /// Calls `visit` with the identity and position of every point within `view_radius_m` of
    /// (x, y), identities increasing.
    pub fn for_each_near(&self, x_m: f64, y_m: f64, mut visit: impl FnMut(u64, &[f64; 3])) {
        let r = self.view_radius_m;
        let limit = (CELL_OFFSET - 1) as f64;
        let cell = |v: f64| (v / self.spacing_m).floor().clamp(-limit, limit) as i64;
        for cx in cell(x_m - r)..=cell(x_m + r) {
            for cy in cell(y_m - r)..=cell(y_m + r) {
                let (id, p) = self.point_of_cell(cx, cy);
                if (p[0] - x_m).hypot(p[1] - y_m) <= r {
                    visit(id, &p);
                }
            }
        }
    }
}

/// One step of the splitmix64 generator.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The 3D points: an explicit list (a point's index is its identity, the simulator's feature
/// matching) or a generated [`PointField`].
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    points_m: Vec<[f64; 3]>,
    field: Option<PointField>,
}

/// Size of the point masks of a field scene: a mask hides the points whose identity modulo this
/// size it names (vision faults).
pub const FIELD_MASK_SIZE: usize = 1024;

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
        Ok(Self {
            points_m,
            field: None,
        })
    }

    /// A generated field of points ([`PointField`]), checked.
    pub fn from_field(field: PointField) -> Result<Self, SimError> {
        field.check()?;
        Ok(Self {
            points_m: Vec::new(),
            field: Some(field),
        })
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
            field: None,
        }
    }

    /// The explicit points [m] (none for a field).
    pub fn points(&self) -> &[[f64; 3]] {
        &self.points_m
    }

    /// The generated field, if the scene is one.
    pub fn field(&self) -> Option<&PointField> {
        self.field.as_ref()
    }

    /// Number of explicit points (0 for a field).
    pub fn len(&self) -> usize {
        self.points_m.len()
    }

    /// True when there are no explicit points (a field).
    pub fn is_empty(&self) -> bool {
        self.points_m.is_empty()
    }

    /// How many point identities a mask of the vision faults covers: the explicit points, or
    /// [`FIELD_MASK_SIZE`] for a field.
    pub fn mask_size(&self) -> usize {
        if self.field.is_some() {
            FIELD_MASK_SIZE
        } else {
            self.points_m.len()
        }
    }

    /// Calls `visit` with the identity and position of every point the camera at (x, y) may
    /// see, identities increasing: every explicit point (its index), or the field's points
    /// within its view radius.
    pub fn for_each_near(&self, x_m: f64, y_m: f64, mut visit: impl FnMut(u64, &[f64; 3])) {
        match &self.field {
            Some(field) => field.for_each_near(x_m, y_m, visit),
            None => {
                for (j, p) in self.points_m.iter().enumerate() {
                    visit(j as u64, p);
                }
            }
        }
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

    #[test]
    fn a_field_is_the_same_wherever_it_is_asked_and_covers_the_plane() {
        let field = PointField {
            spacing_m: 4.0,
            z_min_m: 12.0,
            z_max_m: 18.0,
            view_radius_m: 30.0,
            seed: 5,
        };
        let near = |x: f64, y: f64| {
            let mut v = Vec::new();
            field.for_each_near(x, y, |id, p| v.push((id, *p)));
            v
        };
        let a = near(0.0, 0.0);
        // About pi r^2 / spacing^2 = 177 points, identities increasing, heights in range.
        assert!((150..210).contains(&a.len()), "{}", a.len());
        assert!(a.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(a.iter().all(|(_, p)| (12.0..=18.0).contains(&p[2])));
        assert!(a.iter().all(|(_, p)| p[0].hypot(p[1]) <= 30.0));
        // Asked from elsewhere, the shared points are the same points.
        let b = near(10.0, 1000.0);
        let c = near(10.0, 1000.0);
        assert_eq!(b, c);
        let far: Vec<_> = near(10.0, 1010.0);
        let shared = b.iter().filter(|q| far.contains(q)).count();
        assert!(shared > 100, "{shared}");
        // A different seed gives a different field.
        let other = PointField { seed: 6, ..field };
        assert_ne!(other.point_of_cell(3, 4).1, field.point_of_cell(3, 4).1);
        // One point per cell: every 4 m x 4 m cell holds its own point.
        let (_, p) = field.point_of_cell(-3, 7);
        assert!((-12.0..-8.0).contains(&p[0]) && (28.0..32.0).contains(&p[1]));
        assert!(Scene::from_field(PointField {
            spacing_m: 0.0,
            ..field
        })
        .is_err());
        assert!(Scene::from_field(PointField {
            z_max_m: 11.0,
            ..field
        })
        .is_err());
        let scene = Scene::from_field(field).unwrap();
        assert_eq!(scene.mask_size(), FIELD_MASK_SIZE);
    }
}
