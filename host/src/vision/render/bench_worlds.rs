//! The worlds `vpf bench render` times and the renderer's equivalence tests render: one 640x480
//! camera of each kind in the world of its kind (walls along an arc for the perspective camera, a
//! ceiling for the catadioptric ones, a room for the fisheye), at poses along the arc.

use super::pose::CameraPose;
use super::scene::TexturedScene;
use super::texture::Texture;
use crate::camera::{Camera, CameraError, CameraIntrinsics};

/// One camera kind in the world of its kind.
#[derive(Clone, Debug)]
pub struct BenchWorld {
    /// The camera kind and its world, e.g. `perspective (walls)`.
    pub name: &'static str,
    /// The 640x480 camera.
    pub camera: Camera,
    /// Its world.
    pub scene: TexturedScene,
    /// Height of the camera above the floor [m].
    pub height_m: f64,
    /// The route the poses follow (ground points 5 cm apart) [m].
    pub route_m: Vec<[f64; 2]>,
}

impl BenchWorld {
    /// The pose of frame `i`: every 7th route point (wrapping), heading along the route.
    pub fn pose(&self, i: usize) -> CameraPose {
        let n = self.route_m.len().saturating_sub(1).max(1);
        let k = (i * 7) % n;
        let p = self.route_m[k.min(self.route_m.len() - 1)];
        let q = self.route_m[(k + 1).min(self.route_m.len() - 1)];
        let phi = -(q[0] - p[0]).atan2(q[1] - p[1]);
        CameraPose::planar(p[0], p[1], phi, self.height_m)
    }
}

/// The benchmark worlds: perspective (walls), paracatadioptric and hypercatadioptric (ceiling),
/// fisheye (room), each camera 640x480, along a gentle arc of 8 m (radius 10 m).
pub fn bench_worlds() -> Result<Vec<BenchWorld>, CameraError> {
    let k = |f: f64, xi: f64| CameraIntrinsics::new(f, f, 319.5, 239.5, xi);
    let arc: Vec<[f64; 2]> = (0..=160)
        .map(|i| {
            let a = f64::from(i) * 0.05 / 10.0;
            [10.0 * (1.0 - a.cos()), 10.0 * a.sin()]
        })
        .collect();
    let texture = Texture::default();
    let world = |name, camera, scene, height_m| BenchWorld {
        name,
        camera,
        scene,
        height_m,
        route_m: arc.clone(),
    };
    Ok(vec![
        world(
            "perspective (walls)",
            Camera::perspective_forward(k(500.0, 0.0), 640, 480)?,
            TexturedScene::walls_along(&arc, 1.0, 2.0, 0.5, texture),
            0.3,
        ),
        world(
            "paracatadioptric (ceiling)",
            Camera::paracatadioptric_up(k(300.0, 1.0), 640, 480)?,
            TexturedScene::ceiling(&arc, 3.0, 4.0, texture),
            0.0,
        ),
        world(
            "hypercatadioptric (ceiling)",
            Camera::hypercatadioptric_up(k(290.0, 0.9662), 640, 480)?,
            TexturedScene::ceiling(&arc, 3.0, 4.0, texture),
            0.0,
        ),
        world(
            "fisheye (room)",
            Camera::fisheye_forward(k(374.0, 1.6), 640, 480)?,
            TexturedScene::room(&arc, 2.0, 3.0, &[], texture),
            0.5,
        ),
    ])
}
