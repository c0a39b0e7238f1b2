//! A small ray-cast test world for the image front end's tests and `vpf bench estimator`: a closed
//! rectangular room whose walls, floor and ceiling carry the procedural [`Texture`], seen through
//! any camera of the unified model from a planar robot pose. Only what tests and benchmarks need
//! (no lighting, no noise); the scenario renderer is the full one.

use super::texture::{Texture, DEFAULT_GAIN, DEFAULT_OFFSET};
use crate::camera::Camera;
use image::GrayImage;
use rayon::prelude::*;

/// A planar robot pose in the room: position [m], heading [rad] (phi = 0 drives along +y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoomPose {
    /// x [m].
    pub x_m: f64,
    /// y [m].
    pub y_m: f64,
    /// Heading phi [rad].
    pub phi_rad: f64,
}

impl RoomPose {
    /// Where `other` lies in this pose's frame: (lateral to the right, forward) [m], t of method.md §3.2.
    pub fn local_of(&self, other: &RoomPose) -> (f64, f64) {
        let (s, c) = self.phi_rad.sin_cos();
        let d = [other.x_m - self.x_m, other.y_m - self.y_m];
        (d[0] * c + d[1] * s, -d[0] * s + d[1] * c)
    }
}

/// The TT measurement's true values (method.md §3.2) for views (target, previous, current):
/// m = t_x2 / (-t_y1), f2 = t_y2 / (-t_y1).
pub fn true_tt_m_f2(target: &RoomPose, previous: &RoomPose, current: &RoomPose) -> (f64, f64) {
    let (tx2, ty2) = current.local_of(target);
    let (_, ty1) = previous.local_of(target);
    (tx2 / -ty1, ty2 / -ty1)
}

/// A textured box room: walls at x = ±half_width, y = ±half_length, floor z = 0, ceiling z = height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Room {
    /// Half the room's width [m].
    pub half_width_m: f64,
    /// Half the room's length [m].
    pub half_length_m: f64,
    /// Ceiling height [m].
    pub height_m: f64,
    /// Camera height above the floor [m].
    pub camera_height_m: f64,
    /// Texture units per metre on every surface.
    pub texels_per_m: f64,
    /// Seed of the surfaces' textures.
    pub seed: u64,
}

impl Default for Room {
    fn default() -> Self {
        Room {
            half_width_m: 2.0,
            half_length_m: 6.0,
            height_m: 2.5,
            camera_height_m: 1.0,
            texels_per_m: 120.0,
            seed: 1,
        }
    }
}

impl Room {
    /// Intensity [0, 1] seen along world direction `d` from world point `o`.
    fn shade(&self, o: [f64; 3], d: [f64; 3]) -> f64 {
        let mut best = (f64::INFINITY, 0.5);
        let planes = [
            (0, self.half_width_m),
            (0, -self.half_width_m),
            (1, self.half_length_m),
            (1, -self.half_length_m),
            (2, self.height_m),
            (2, 0.0),
        ];
        for (k, (axis, at)) in planes.into_iter().enumerate() {
            if d[axis].abs() < 1e-12 {
                continue;
            }
            let t = (at - o[axis]) / d[axis];
            if t <= 1e-9 || t >= best.0 {
                continue;
            }
            let p = [o[0] + t * d[0], o[1] + t * d[1], o[2] + t * d[2]];
            let (a, b) = match axis {
                0 => (p[1], p[2]),
                1 => (p[0], p[2]),
                _ => (p[0], p[1]),
            };
            let tex = Texture::new(self.seed.wrapping_mul(31).wrapping_add(k as u64), 24.0);
            best = (t, tex.value(a * self.texels_per_m, b * self.texels_per_m));
        }
        best.1
    }

    /// The image `camera` sees from `pose`: 8-bit, pixels outside the camera model black.
    pub fn render(&self, camera: &Camera, pose: &RoomPose) -> GrayImage {
        let (w, h) = (camera.width_px(), camera.height_px());
        let (s, c) = pose.phi_rad.sin_cos();
        let (right, forward) = ([c, s], [-s, c]);
        let origin = [pose.x_m, pose.y_m, self.camera_height_m];
        let rows: Vec<Vec<u8>> = (0..h)
            .into_par_iter()
            .map(|v| {
                (0..w)
                    .map(|u| {
                        let Some(r) = camera.lift([f64::from(u), f64::from(v)]) else {
                            return 0;
                        };
                        // Canonical X right, Y down, Z forward -> world.
                        let d = [
                            r.x * right[0] + r.z * forward[0],
                            r.x * right[1] + r.z * forward[1],
                            -r.y,
                        ];
                        let g = DEFAULT_GAIN * self.shade(origin, d) + DEFAULT_OFFSET;
                        g.round().clamp(0.0, 255.0) as u8
                    })
                    .collect()
            })
            .collect();
        GrayImage::from_raw(w, h, rows.concat()).unwrap_or_else(|| GrayImage::new(w, h))
    }
}
