//! Synthetic camera images: textured planar worlds ray-cast through any camera of the unified
//! model (method.md §2), so perspective, catadioptric and fisheye images of one world exist.
//!
//! For each pixel (x, y) the renderer lifts the pixel coordinate (x, y) itself (a pixel's centre is
//! at its integer coordinates, as the trackers assume) to its canonical ray once, when it is built.
//! A frame rotates the rays by the camera's pose, meets the scene's rectangles, and samples their
//! procedural textures band-limited to the pixel's footprint; then the [`ImageSettings`] apply:
//! lighting, vignetting, blur, sensor noise, rounding to 8 bits. A pixel that does not lift (outside
//! the model) is black. The same scene, pose, settings and frame index give the same image.

mod bench_worlds;
mod effects;
mod pose;
mod room;
mod scene;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_equivalence;
mod texture;
mod trace;

pub use bench_worlds::{bench_worlds, BenchWorld};
pub use effects::{ImageSettings, STREAM_LIGHTING, STREAM_SENSOR_NOISE};
pub use pose::CameraPose;
pub use room::{BoxRoom, RoomView};
pub use scene::{BoxSpec, TexturedRect, TexturedScene};
pub use texture::Texture;
pub use trace::{trace, Hit};

use crate::camera::Camera;
use image::GrayImage;
use nalgebra::Vector3;
use rayon::prelude::*;

use trace::TILE_PX;

/// Why a render setting is refused: the setting's name and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum RenderError {
    /// A setting of [`ImageSettings`] is out of range.
    Setting {
        /// The setting (`noise_sigma`, `vignetting`, ...).
        field: &'static str,
        /// What is wrong, worded to follow the name (`= -1 must be >= 0`).
        problem: String,
    },
}

impl RenderError {
    /// A refused setting.
    pub fn setting(field: &'static str, problem: impl Into<String>) -> Self {
        RenderError::Setting {
            field,
            problem: problem.into(),
        }
    }

    /// The setting the error is about.
    pub fn field(&self) -> &'static str {
        match self {
            RenderError::Setting { field, .. } => field,
        }
    }

    /// What is wrong with it.
    pub fn problem(&self) -> &str {
        match self {
            RenderError::Setting { problem, .. } => problem,
        }
    }
}

impl std::fmt::Display for RenderError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {}", self.field(), self.problem())
    }
}

impl std::error::Error for RenderError {}

/// A tile's cone of rays: unit axis (canonical frame) and cosine and sine of its half-angle.
#[derive(Clone, Copy, Debug)]
struct TileCone {
    axis: Vector3<f64>,
    cos_half: f32,
    /// Sine of the half-angle, `None` when it exceeds 90 degrees.
    sin_half: Option<f32>,
}

/// Renders images of one camera: its per-pixel rays, angular pixel sizes and vignetting,
/// computed once.
#[derive(Clone, Debug)]
pub struct Renderer {
    width: usize,
    height: usize,
    /// Canonical unit ray per pixel, row-major; `None` where the pixel does not lift.
    rays: Vec<Option<[f32; 3]>>,
    /// Angular size of each pixel [rad].
    spread_rad: Vec<f32>,
    /// Squared distance from the image centre over the squared half diagonal, per pixel.
    radius2: Vec<f32>,
    /// Cones of the tiles, row-major (`tiles_x` per row); `None` for a tile no pixel of which lifts.
    tiles: Vec<Option<TileCone>>,
    tiles_x: usize,
    /// Cone of all the tiles; `None` when no pixel lifts.
    image: Option<TileCone>,
}

impl TileCone {
    /// The cone around the unit `axis` with half-angle `half_rad`.
    fn new(axis: Vector3<f64>, half_rad: f64) -> Self {
        TileCone {
            axis,
            cos_half: if half_rad >= std::f64::consts::PI {
                -1.0
            } else {
                half_rad.cos() as f32
            },
            sin_half: (half_rad < std::f64::consts::FRAC_PI_2).then(|| half_rad.sin() as f32),
        }
    }
}

/// Angle between two unit rays [rad].
fn angle(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

impl Renderer {
    /// The renderer of `camera`: lifts every pixel once.
    pub fn new(camera: &Camera) -> Self {
        let (width, height) = (camera.width_px() as usize, camera.height_px() as usize);
        let intrinsics = camera.intrinsics();
        let lift = |x: f64, y: f64| intrinsics.lift([x, y]).map(|r| camera.r_mount() * r);
        let per_row: Vec<Vec<(Option<Vector3<f64>>, f32)>> = (0..height)
            .into_par_iter()
            .map(|y| {
                (0..width)
                    .map(|x| {
                        let (xf, yf) = (x as f64, y as f64);
                        let ray = camera.lift([xf, yf]);
                        // The pixel's angular size: the larger of its width and height as seen
                        // by the rays through the middles of its sides.
                        let across = |a: Option<Vector3<f64>>, b: Option<Vector3<f64>>| {
                            a.zip(b).map(|(a, b)| angle(&a, &b))
                        };
                        let w = across(lift(xf - 0.5, yf), lift(xf + 0.5, yf));
                        let h = across(lift(xf, yf - 0.5), lift(xf, yf + 0.5));
                        let spread = w.into_iter().chain(h).fold(0.0f64, f64::max);
                        (ray, spread as f32)
                    })
                    .collect()
            })
            .collect();
        let (cx, cy) = (0.5 * (width as f32 - 1.0), 0.5 * (height as f32 - 1.0));
        let half_diagonal2 = (cx * cx + cy * cy).max(1.0);
        let mut rays = Vec::with_capacity(width * height);
        let mut spread_rad = Vec::with_capacity(width * height);
        let mut radius2 = Vec::with_capacity(width * height);
        for (y, row) in per_row.iter().enumerate() {
            for (x, (ray, spread)) in row.iter().enumerate() {
                rays.push(ray.map(|r| [r.x as f32, r.y as f32, r.z as f32]));
                spread_rad.push(*spread);
                let (dx, dy) = (x as f32 - cx, y as f32 - cy);
                radius2.push((dx * dx + dy * dy) / half_diagonal2);
            }
        }
        let tiles_x = width.div_ceil(TILE_PX);
        let tiles_y = height.div_ceil(TILE_PX);
        let tiles = (0..tiles_x * tiles_y)
            .map(|t| {
                let (tx, ty) = (t % tiles_x, t / tiles_x);
                let pixels = (ty * TILE_PX..((ty + 1) * TILE_PX).min(height)).flat_map(|y| {
                    (tx * TILE_PX..((tx + 1) * TILE_PX).min(width)).map(move |x| (x, y))
                });
                let lifted: Vec<(Vector3<f64>, f64)> = pixels
                    .filter_map(|(x, y)| per_row[y][x].0.map(|r| (r, f64::from(per_row[y][x].1))))
                    .collect();
                let sum: Vector3<f64> = lifted.iter().map(|(r, _)| r).sum();
                let axis = sum.try_normalize(1e-12)?;
                // Half-angle: the farthest ray, widened by its pixel's size.
                let half = lifted
                    .iter()
                    .map(|(r, s)| angle(&axis, r) + s)
                    .fold(0.0f64, f64::max);
                Some(TileCone::new(axis, half))
            })
            .collect::<Vec<_>>();
        // The cone of the whole image: around the tiles' mean axis, out to the farthest tile's
        // edge (the half-angles widened slightly for the rounding of their f32 cosines).
        let image = tiles
            .iter()
            .flatten()
            .map(|t| t.axis)
            .sum::<Vector3<f64>>()
            .try_normalize(1e-12)
            .map(|axis| {
                let half = tiles
                    .iter()
                    .flatten()
                    .map(|t| angle(&axis, &t.axis) + f64::from(t.cos_half).acos() + 1e-4)
                    .fold(0.0f64, f64::max);
                TileCone::new(axis, half)
            });
        Self {
            width,
            height,
            rays,
            spread_rad,
            radius2,
            tiles,
            tiles_x,
            image,
        }
    }

    /// Image width [px].
    pub fn width_px(&self) -> u32 {
        self.width as u32
    }

    /// Image height [px].
    pub fn height_px(&self) -> u32 {
        self.height as u32
    }

    /// The canonical unit ray of pixel (x, y), `None` outside the image or the model.
    pub fn ray(&self, x: u32, y: u32) -> Option<Vector3<f64>> {
        let (x, y) = (x as usize, y as usize);
        if x >= self.width || y >= self.height {
            return None;
        }
        self.rays[y * self.width + x]
            .map(|r| Vector3::new(f64::from(r[0]), f64::from(r[1]), f64::from(r[2])))
    }

    /// The grey levels the lens forms from `scene` at `pose`, before any [`ImageSettings`]
    /// effect (row-major, `width * height` values in 0 to 255).
    pub fn radiance(&self, scene: &TexturedScene, pose: &CameraPose) -> Vec<f32> {
        let rects = trace::frame_rects(scene, &pose.centre_m);
        let m = pose.world_from_canonical;
        let rotation: [[f32; 3]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)] as f32));
        let rotation = &rotation;
        // Nearest first, so a pixel stops at the first rectangle beyond its hit.
        let mut by_distance: Vec<u32> = (0..rects.len() as u32).collect();
        by_distance.sort_by(|&a, &b| {
            rects[a as usize]
                .near_m
                .total_cmp(&rects[b as usize].near_m)
        });
        // Only the rectangles the image's cone may see go to the tiles' culling.
        if let Some(cone) = self.image {
            let a = pose.world_from_canonical * cone.axis;
            let axis = [a.x as f32, a.y as f32, a.z as f32];
            by_distance.retain(|&k| {
                trace::rect_meets_cone(&rects[k as usize], &axis, cone.cos_half, cone.sin_half)
            });
        }
        let by_distance = &by_distance;
        let mut out = vec![0.0f32; self.width * self.height];
        out.par_chunks_mut(self.width * TILE_PX)
            .enumerate()
            .for_each(|(ty, band)| {
                let mut candidates: Vec<Vec<u32>> = Vec::with_capacity(self.tiles_x);
                for tx in 0..self.tiles_x {
                    let list = match self.tiles[ty * self.tiles_x + tx] {
                        Some(cone) => {
                            let a = pose.world_from_canonical * cone.axis;
                            let axis = [a.x as f32, a.y as f32, a.z as f32];
                            by_distance
                                .iter()
                                .copied()
                                .filter(|&k| {
                                    trace::rect_meets_cone(
                                        &rects[k as usize],
                                        &axis,
                                        cone.cos_half,
                                        cone.sin_half,
                                    )
                                })
                                .collect()
                        }
                        None => Vec::new(),
                    };
                    candidates.push(list);
                }
                let mut scratch = trace::RowScratch::default();
                for (row_in_band, row) in band.chunks_mut(self.width).enumerate() {
                    let start = (ty * TILE_PX + row_in_band) * self.width;
                    let end = start + self.width;
                    trace::shade_row(
                        &rects,
                        &candidates,
                        &self.rays[start..end],
                        &self.spread_rad[start..end],
                        rotation,
                        scene.background,
                        row,
                        &mut scratch,
                    );
                }
            });
        out
    }

    /// The 8-bit image of `scene` from `pose` with the effects of `settings`; `frame` indexes the
    /// random streams (noise, lighting jitter), so frames of one seed differ and repeat exactly.
    pub fn render(
        &self,
        scene: &TexturedScene,
        pose: &CameraPose,
        settings: &ImageSettings,
        frame: u64,
    ) -> GrayImage {
        let mut values = self.radiance(scene, pose);
        let (gain, offset) = settings.lighting(frame);
        let vignetting = settings.vignetting;
        if gain != 1.0 || offset != 0.0 || vignetting > 0.0 {
            values
                .par_chunks_mut(self.width)
                .zip(self.radius2.par_chunks(self.width))
                .for_each(|(row, r2)| {
                    for (v, r2) in row.iter_mut().zip(r2) {
                        *v = (gain * *v + offset) * (1.0 - vignetting * r2);
                    }
                });
        }
        effects::blur(&mut values, self.width, self.height, settings.blur_sigma_px);
        let mut pixels = vec![0u8; self.width * self.height];
        pixels
            .par_chunks_mut(self.width)
            .zip(values.par_chunks(self.width))
            .enumerate()
            .for_each(|(y, (out, row))| effects::quantise_row(row, out, settings, frame, y as u64));
        GrayImage::from_raw(self.width as u32, self.height as u32, pixels)
            .unwrap_or_else(|| GrayImage::new(self.width as u32, self.height as u32))
    }
}
