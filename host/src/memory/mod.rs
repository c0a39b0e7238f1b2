//! The visual memory on disk (docs/memory.md): a directory with `memory.json` (format version,
//! calibration, key images with their features and matches, m_ki and spacing per segment) and the
//! key images as PNG. `vpf teach` writes it ([`teach`]), the replay reads it; loading validates
//! everything and names the file and field of the first problem.

mod error;
pub mod image_error;
mod load;
pub mod plan;
pub mod replay;
pub mod teach;
#[cfg(test)]
mod tests;

pub use error::MemoryError;

use crate::camera::{Camera, CameraConfig, CameraError};
use image::GrayImage;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Version of the memory.json format written by this build (loading accepts only this one).
pub const FORMAT_VERSION: u32 = 1;

/// Name of the index file in a memory directory.
pub const INDEX_FILE: &str = "memory.json";

/// One key image with its features and their matches in the previous key image.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyImage {
    /// The image (the camera's size).
    pub image: GrayImage,
    /// Name of the input frame it was taken from.
    pub source: String,
    /// Index of that frame in the teach sequence.
    pub frame_index: usize,
    /// Distance driven from the first frame by the wheel odometry [m], when there was odometry.
    pub odometry_m: Option<f64>,
    /// Features of this key image [px].
    pub features: Vec<[f64; 2]>,
    /// Matches with the previous key image: (index in `features`, index in the previous key's
    /// `features`). Empty for the first key.
    pub matches: Vec<[usize; 2]>,
}

/// What the memory knows of the segment ending at a key image.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentInfo {
    /// Index of the segment's target key image (1 for the first segment).
    pub target_key: usize,
    /// m_ki of the segment (method.md §3.3).
    pub m_ki: f64,
    /// Taught spacing from the previous key [m], by odometry; `None` without odometry.
    pub spacing_m: Option<f64>,
    /// Frames of the teach sequence between the previous key and this one.
    pub spacing_frames: usize,
}

/// A visual memory: the camera, the key images and the segments between them.
#[derive(Clone, Debug, PartialEq)]
pub struct VisualMemory {
    /// The camera the key images were taken with.
    pub calibration: CameraConfig,
    /// Key images in route order.
    pub keys: Vec<KeyImage>,
    /// Segment i-1 ends at key i: `segments.len() == keys.len() - 1`.
    pub segments: Vec<SegmentInfo>,
}

/// The JSON form of a key image.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct KeyRecord {
    image: String,
    source: String,
    frame_index: usize,
    odometry_m: Option<f64>,
    features: Vec<[f64; 2]>,
    matches: Vec<[usize; 2]>,
}

/// The JSON form of memory.json.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Index {
    format_version: u32,
    calibration: CameraConfig,
    keys: Vec<KeyRecord>,
    segments: Vec<SegmentInfo>,
}

/// File name of key image `i` in a memory directory.
pub fn key_file_name(i: usize) -> String {
    format!("key_{i:04}.png")
}

impl VisualMemory {
    /// The calibrated camera.
    pub fn camera(&self) -> Result<Camera, CameraError> {
        Camera::from_config(&self.calibration)
    }

    /// Writes the memory into directory `dir` (created if needed): memory.json and one PNG per key.
    pub fn save(&self, dir: &Path) -> Result<(), MemoryError> {
        let io = |file: &Path, e: &dyn std::fmt::Display| MemoryError::Io {
            file: file.to_path_buf(),
            message: e.to_string(),
        };
        std::fs::create_dir_all(dir).map_err(|e| io(dir, &e))?;
        let mut keys = Vec::with_capacity(self.keys.len());
        for (i, k) in self.keys.iter().enumerate() {
            let name = key_file_name(i);
            let path = dir.join(&name);
            k.image.save(&path).map_err(|e| io(&path, &e))?;
            keys.push(KeyRecord {
                image: name,
                source: k.source.clone(),
                frame_index: k.frame_index,
                odometry_m: k.odometry_m,
                features: k.features.clone(),
                matches: k.matches.clone(),
            });
        }
        let index = Index {
            format_version: FORMAT_VERSION,
            calibration: self.calibration,
            keys,
            segments: self.segments.clone(),
        };
        let path = dir.join(INDEX_FILE);
        let text = serde_json::to_string_pretty(&index).map_err(|e| io(&path, &e))?;
        std::fs::write(&path, text).map_err(|e| io(&path, &e))
    }

    /// Reads and validates the memory in directory `dir`.
    pub fn load(dir: &Path) -> Result<VisualMemory, MemoryError> {
        load::load(dir)
    }

    /// Pixel pairs of segment `target` (its target key's features matched to the previous key):
    /// (pixels in key `target`, pixels in key `target - 1`). Empty for key 0 or out of range.
    pub fn segment_matches(&self, target: usize) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
        let (Some(t), Some(p)) = (
            self.keys.get(target),
            target.checked_sub(1).and_then(|i| self.keys.get(i)),
        ) else {
            return (Vec::new(), Vec::new());
        };
        t.matches
            .iter()
            .filter_map(|[a, b]| Some((*t.features.get(*a)?, *p.features.get(*b)?)))
            .unzip()
    }
}
