//! Textured planar worlds: rectangles (walls, floor, ceiling, the faces of boxes), each with its
//! own procedural texture, and builders for the worlds of the paper-like routes.
//!
//! World frame: x and y horizontal, z up [m] (as the simulator's scene points).

use super::texture::Texture;
use nalgebra::Vector3;

/// A textured rectangle: the points `corner + a * u_axis + b * v_axis` for `a` in [0, size_u],
/// `b` in [0, size_v]; both faces are seen. The texture is indexed by (a, b) [m].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TexturedRect {
    /// A corner [m].
    pub corner_m: Vector3<f64>,
    /// Unit direction of the first side.
    pub u_axis: Vector3<f64>,
    /// Unit direction of the second side (orthogonal to the first).
    pub v_axis: Vector3<f64>,
    /// Side lengths along `u_axis` and `v_axis` [m].
    pub size_m: [f64; 2],
    /// The surface.
    pub texture: Texture,
}

impl TexturedRect {
    /// The rectangle spanned by the edge vectors `u_m` and `v_m` from `corner_m`; `None` if an edge
    /// is (nearly) zero or they are not orthogonal.
    pub fn new(
        corner_m: Vector3<f64>,
        u_m: Vector3<f64>,
        v_m: Vector3<f64>,
        texture: Texture,
    ) -> Option<Self> {
        let (lu, lv) = (u_m.norm(), v_m.norm());
        if !(lu > 1e-9 && lv > 1e-9 && corner_m.iter().all(|x| x.is_finite())) {
            return None;
        }
        let (u_axis, v_axis) = (u_m / lu, v_m / lv);
        if u_axis.dot(&v_axis).abs() > 1e-6 {
            return None;
        }
        Some(Self {
            corner_m,
            u_axis,
            v_axis,
            size_m: [lu, lv],
            texture,
        })
    }

    /// Unit normal u x v.
    pub fn normal(&self) -> Vector3<f64> {
        self.u_axis.cross(&self.v_axis)
    }

    /// The world point at texture coordinates (a, b) [m].
    pub fn point_at(&self, a_m: f64, b_m: f64) -> Vector3<f64> {
        self.corner_m + self.u_axis * a_m + self.v_axis * b_m
    }

    /// The grey level at texture coordinates (a, b) [m] seen sharply.
    pub fn value_at(&self, a_m: f64, b_m: f64) -> f32 {
        self.texture.sample_sharp(a_m as f32, b_m as f32)
    }
}

/// A box standing on the ground: centre (x, y), size (along its own x, y, and height), yaw.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// Centre of the footprint (x, y) [m].
    pub centre_m: [f64; 2],
    /// Width, depth, height [m].
    pub size_m: [f64; 3],
    /// Rotation about the vertical [rad].
    #[serde(default)]
    pub yaw_rad: f64,
}

/// A world of textured rectangles and the grey level of rays that hit none.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct TexturedScene {
    /// The rectangles.
    pub rects: Vec<TexturedRect>,
    /// Grey level where a ray hits nothing (0 to 255).
    pub background: f32,
}

/// Axis-aligned bounds (min x, min y, max x, max y) of points, grown by `margin_m`.
fn bounds(points_m: &[[f64; 2]], margin_m: f64) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for p in points_m {
        b = [
            b[0].min(p[0]),
            b[1].min(p[1]),
            b[2].max(p[0]),
            b[3].max(p[1]),
        ];
    }
    if !b.iter().all(|x| x.is_finite()) {
        b = [0.0; 4];
    }
    [
        b[0] - margin_m,
        b[1] - margin_m,
        b[2] + margin_m,
        b[3] + margin_m,
    ]
}

impl TexturedScene {
    /// An empty scene with a mid-grey background.
    pub fn new() -> Self {
        Self {
            rects: Vec::new(),
            background: 0.0,
        }
    }

    /// Adds a rectangle with a texture seeded by `seed` and the rectangle's index.
    fn push(&mut self, rect: Option<TexturedRect>) {
        if let Some(r) = rect {
            self.rects.push(r);
        }
    }

    /// A horizontal rectangle [x0, x1] x [y0, y1] at height `z_m`.
    pub fn add_horizontal(&mut self, b: [f64; 4], z_m: f64, texture: Texture) {
        self.push(TexturedRect::new(
            Vector3::new(b[0], b[1], z_m),
            Vector3::new(b[2] - b[0], 0.0, 0.0),
            Vector3::new(0.0, b[3] - b[1], 0.0),
            texture,
        ));
    }

    /// A vertical rectangle from ground point `a` to `b`, from height `z0_m` to `z1_m`.
    pub fn add_vertical(
        &mut self,
        a: [f64; 2],
        b: [f64; 2],
        z0_m: f64,
        z1_m: f64,
        texture: Texture,
    ) {
        self.push(TexturedRect::new(
            Vector3::new(a[0], a[1], z0_m),
            Vector3::new(b[0] - a[0], b[1] - a[1], 0.0),
            Vector3::new(0.0, 0.0, z1_m - z0_m),
            texture,
        ));
    }

    /// A box: four side faces and the top, textures seeded from `texture.seed`.
    pub fn add_box(&mut self, spec: &BoxSpec, texture: Texture) {
        let (s, c) = spec.yaw_rad.sin_cos();
        let [w, d, h] = spec.size_m;
        let corner = |sx: f64, sy: f64| {
            let (a, b) = (sx * w / 2.0, sy * d / 2.0);
            [
                spec.centre_m[0] + c * a - s * b,
                spec.centre_m[1] + s * a + c * b,
            ]
        };
        let ring = [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(1.0, 1.0),
            corner(-1.0, 1.0),
        ];
        for k in 0..4 {
            let t = texture.with_seed(texture.seed.wrapping_add(k as u64 + 1));
            self.add_vertical(ring[k], ring[(k + 1) % 4], 0.0, h, t);
        }
        let top = texture.with_seed(texture.seed.wrapping_add(5));
        self.push(TexturedRect::new(
            Vector3::new(ring[0][0], ring[0][1], h),
            Vector3::new(ring[1][0] - ring[0][0], ring[1][1] - ring[0][1], 0.0),
            Vector3::new(ring[3][0] - ring[0][0], ring[3][1] - ring[0][1], 0.0),
            top,
        ));
    }

    /// A textured ceiling at `height_m` over the route `route_m` (ground points), `margin_m`
    /// beyond it on every side: the world of an upward-looking catadioptric camera.
    pub fn ceiling(route_m: &[[f64; 2]], height_m: f64, margin_m: f64, texture: Texture) -> Self {
        let mut scene = Self::new();
        scene.add_horizontal(bounds(route_m, margin_m), height_m, texture);
        scene
    }

    /// Textured walls `distance_m` either side of the route `route_m` (ground points along it),
    /// `height_m` high, in panels about `panel_m` long, a wall across the route `distance_m`
    /// beyond each end, and a textured floor under it all: the world of a forward-looking camera.
    pub fn walls_along(
        route_m: &[[f64; 2]],
        distance_m: f64,
        height_m: f64,
        panel_m: f64,
        texture: Texture,
    ) -> Self {
        let mut scene = Self::new();
        let mut seed = texture.seed;
        let mut next = || {
            seed = seed.wrapping_add(1);
            texture.with_seed(seed)
        };
        let pts = panel_points(route_m, panel_m.max(0.05));
        if pts.len() < 2 {
            return scene;
        }
        let normal_at = |k: usize| {
            let (a, b) = (pts[k.saturating_sub(1)], pts[(k + 1).min(pts.len() - 1)]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let n = dx.hypot(dy).max(1e-12);
            ([dx / n, dy / n], [dy / n, -dx / n])
        };
        for side in [1.0, -1.0] {
            for k in 0..pts.len() - 1 {
                let off = |j: usize| {
                    let (_, r) = normal_at(j);
                    let d = side * distance_m;
                    [pts[j][0] + d * r[0], pts[j][1] + d * r[1]]
                };
                scene.add_vertical(off(k), off(k + 1), 0.0, height_m, next());
            }
        }
        for (k, sign) in [(0, -1.0), (pts.len() - 1, 1.0)] {
            let (t, r) = normal_at(k);
            let c = [
                pts[k][0] + sign * distance_m * t[0],
                pts[k][1] + sign * distance_m * t[1],
            ];
            let a = [c[0] - distance_m * r[0], c[1] - distance_m * r[1]];
            let b = [c[0] + distance_m * r[0], c[1] + distance_m * r[1]];
            scene.add_vertical(a, b, 0.0, height_m, next());
        }
        let floor = Texture {
            mean: texture.mean * 0.8,
            ..next()
        };
        scene.add_horizontal(bounds(route_m, 2.0 * distance_m), 0.0, floor);
        scene
    }

    /// A closed room around the route `route_m`, `margin_m` beyond it: four walls `height_m` high,
    /// floor, ceiling, and the given boxes: the world of a fisheye camera.
    pub fn room(
        route_m: &[[f64; 2]],
        margin_m: f64,
        height_m: f64,
        boxes: &[BoxSpec],
        texture: Texture,
    ) -> Self {
        let mut scene = Self::new();
        let b = bounds(route_m, margin_m);
        let t = |k: u64| texture.with_seed(texture.seed.wrapping_add(k));
        let ring = [[b[0], b[1]], [b[2], b[1]], [b[2], b[3]], [b[0], b[3]]];
        for k in 0..4 {
            scene.add_vertical(ring[k], ring[(k + 1) % 4], 0.0, height_m, t(k as u64 + 1));
        }
        scene.add_horizontal(
            b,
            0.0,
            Texture {
                mean: texture.mean * 0.8,
                ..t(5)
            },
        );
        scene.add_horizontal(b, height_m, t(6));
        for (k, spec) in boxes.iter().enumerate() {
            scene.add_box(spec, t(10 * (k as u64 + 1)));
        }
        scene
    }
}

/// Points along the polyline `route_m` about `step_m` apart (its first and last included).
fn panel_points(route_m: &[[f64; 2]], step_m: f64) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut since = 0.0;
    for (k, p) in route_m.iter().enumerate() {
        if let Some(prev) = k.checked_sub(1).map(|j| route_m[j]) {
            since += (p[0] - prev[0]).hypot(p[1] - prev[1]);
        }
        if out.is_empty() || since >= step_m || k + 1 == route_m.len() {
            if k + 1 == route_m.len() && since < 0.3 * step_m && out.len() > 1 {
                out.pop();
            }
            out.push(*p);
            since = 0.0;
        }
    }
    out
}
