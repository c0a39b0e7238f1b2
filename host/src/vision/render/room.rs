//! A textured box room seen from planar robot poses: the small world of the front end's tests,
//! the memory's and `vpf estimate`'s examples.

use super::{CameraPose, ImageSettings, Renderer, Texture, TexturedScene};
use crate::camera::Camera;
use crate::geometry::planar_pose::Pose;
use image::GrayImage;

/// A closed room: walls at x = +-`half_width_m` and y = +-`half_length_m`, floor and ceiling,
/// each with its own seeded [`Texture`]; the camera `camera_height_m` above the floor.
#[derive(Clone, Debug, PartialEq)]
pub struct BoxRoom {
    /// The room's surfaces.
    pub scene: TexturedScene,
    /// Height of the camera centre [m].
    pub camera_height_m: f64,
}

impl Default for BoxRoom {
    /// 4 x 12 m, 2.5 m high, the camera 1 m up, the default texture.
    fn default() -> Self {
        BoxRoom::new(2.0, 6.0, 2.5, 1.0, Texture::default())
    }
}

impl BoxRoom {
    /// The room of the given half width and half length, height [m], camera height [m] and
    /// texture (its seed varied per surface).
    pub fn new(
        half_width_m: f64,
        half_length_m: f64,
        height_m: f64,
        camera_height_m: f64,
        texture: Texture,
    ) -> Self {
        let along = (half_length_m - half_width_m).max(0.0);
        let route = [[0.0, -along], [0.0, along]];
        BoxRoom {
            scene: TexturedScene::room(&route, half_width_m, height_m, &[], texture),
            camera_height_m,
        }
    }

    /// The room seen by `camera` (its per-pixel rays computed once, here).
    pub fn view(&self, camera: &Camera) -> RoomView<'_> {
        RoomView {
            room: self,
            renderer: Renderer::new(camera),
        }
    }
}

/// A [`BoxRoom`] and a camera's renderer.
#[derive(Clone, Debug)]
pub struct RoomView<'a> {
    room: &'a BoxRoom,
    renderer: Renderer,
}

impl RoomView<'_> {
    /// The clean image (no effects) from a robot at planar `pose`.
    pub fn render(&self, pose: &Pose) -> GrayImage {
        let at = CameraPose::planar(pose.x_m, pose.y_m, pose.phi_rad, self.room.camera_height_m);
        self.renderer
            .render(&self.room.scene, &at, &ImageSettings::default(), 0)
    }
}
