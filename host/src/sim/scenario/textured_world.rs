//! The `[world]` section: the textured world the renderer draws (a ceiling, walls along the route
//! or a room, with boxes), the image effects, and the frame spacing of the rendered teach drive.

use super::checks::positive;
use crate::camera::Camera;
use crate::sim::error::SimError;
use crate::sim::path::Path;
use crate::vision::render::{BoxSpec, ImageSettings, Texture, TexturedScene};
use serde::{Deserialize, Serialize};

/// Spacing of the route points the world builders follow [m].
const ROUTE_SAMPLE_M: f64 = 0.1;

/// Which textured world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WorldPreset {
    /// A textured ceiling over the route (an upward-looking camera).
    Ceiling,
    /// Textured walls either side of the route, a wall beyond each end, a floor (a forward camera).
    Walls,
    /// A closed room around the route: four walls, floor and ceiling.
    Room,
}

/// The textured world of a scenario; every field has a default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldSection {
    /// The world; default `ceiling` for a camera mounted looking up, `walls` otherwise.
    pub preset: Option<WorldPreset>,
    /// Height of the ceiling above the ground (`ceiling`, `room`) [m].
    pub ceiling_height_m: f64,
    /// Distance of the walls from the route (`walls`) [m].
    pub wall_distance_m: f64,
    /// Height of the walls (`walls`) [m].
    pub wall_height_m: f64,
    /// Length of a wall panel (`walls`; each panel has its own pattern) [m].
    pub panel_m: f64,
    /// How far the ceiling or the room reaches beyond the route (`ceiling`, `room`) [m].
    pub margin_m: f64,
    /// The surfaces' pattern (each surface gets its own seed from `texture.seed`).
    pub texture: Texture,
    /// Boxes standing on the ground (any preset).
    pub boxes: Vec<BoxSpec>,
    /// Distance between two frames of the rendered teach drive (`vpf render`) [m].
    pub frame_step_m: f64,
    /// Image effects (noise, blur, vignetting, lighting).
    pub image: ImageSettings,
}

impl Default for WorldSection {
    fn default() -> Self {
        Self {
            preset: None,
            ceiling_height_m: 3.0,
            wall_distance_m: 1.0,
            wall_height_m: 2.5,
            panel_m: 0.5,
            margin_m: 2.0,
            texture: Texture::default(),
            boxes: Vec::new(),
            frame_step_m: 0.05,
            image: ImageSettings::default(),
        }
    }
}

/// Whether the camera's optical axis points up (within 60 degrees of the vertical).
fn looks_up(camera: &Camera) -> bool {
    // Canonical Y is down: the optical axis (sensor z) in the canonical frame has Y < -0.5.
    camera.r_mount()[(1, 2)] < -0.5
}

impl WorldSection {
    /// The preset in force for `camera`.
    pub fn preset_for(&self, camera: &Camera) -> WorldPreset {
        self.preset.unwrap_or(if looks_up(camera) {
            WorldPreset::Ceiling
        } else {
            WorldPreset::Walls
        })
    }

    /// Checks every value; the error names the file (`origin`) and the field.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        for (field, v) in [
            ("world.ceiling_height_m", self.ceiling_height_m),
            ("world.wall_distance_m", self.wall_distance_m),
            ("world.wall_height_m", self.wall_height_m),
            ("world.panel_m", self.panel_m),
            ("world.margin_m", self.margin_m),
            ("world.frame_step_m", self.frame_step_m),
            ("world.texture.scale_m", f64::from(self.texture.scale_m)),
        ] {
            positive(origin, field, v)?;
        }
        if !(1..=8).contains(&self.texture.levels) {
            return Err(SimError::field(
                origin,
                "world.texture.levels",
                format!("= {} must be in 1..=8", self.texture.levels),
            ));
        }
        for (field, v) in [
            ("world.texture.mean", self.texture.mean),
            ("world.texture.contrast", self.texture.contrast),
        ] {
            if !(v.is_finite() && (0.0..=255.0).contains(&v)) {
                return Err(SimError::field(
                    origin,
                    field,
                    format!("= {v} must be in [0, 255]"),
                ));
            }
        }
        for (k, b) in self.boxes.iter().enumerate() {
            let finite = b.centre_m.iter().all(|v| v.is_finite()) && b.yaw_rad.is_finite();
            if !finite || !b.size_m.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(SimError::field(
                    origin,
                    &format!("world.boxes[{k}]"),
                    ": needs finite centre_m and yaw_rad and a size_m > 0",
                ));
            }
        }
        self.image.check().map_err(|e| {
            SimError::field(origin, &format!("world.image.{}", e.field()), e.problem())
        })
    }

    /// Builds the world along `path` for `camera` (after [`WorldSection::check`]).
    pub fn build(
        &self,
        origin: &str,
        path: &Path,
        camera: &Camera,
    ) -> Result<TexturedScene, SimError> {
        self.check(origin)?;
        let n = (path.length_m() / ROUTE_SAMPLE_M).ceil().max(1.0) as usize;
        let route: Vec<[f64; 2]> = (0..=n)
            .map(|i| {
                let p = path.pose_at(path.length_m() * i as f64 / n as f64);
                [p.x_m, p.y_m]
            })
            .collect();
        let t = self.texture;
        let mut scene = match self.preset_for(camera) {
            WorldPreset::Ceiling => {
                TexturedScene::ceiling(&route, self.ceiling_height_m, self.margin_m, t)
            }
            WorldPreset::Walls => TexturedScene::walls_along(
                &route,
                self.wall_distance_m,
                self.wall_height_m,
                self.panel_m,
                t,
            ),
            WorldPreset::Room => {
                TexturedScene::room(&route, self.margin_m, self.ceiling_height_m, &[], t)
            }
        };
        for (k, b) in self.boxes.iter().enumerate() {
            scene.add_box(b, t.with_seed(t.seed.wrapping_add(1000 + 10 * k as u64)));
        }
        Ok(scene)
    }
}
