//! The `[vision]` section: where the simulator's measurements come from. `points` (the default)
//! matches the scene's 3D points by their index; `pixels` renders the `[world]` into images,
//! teaches the visual memory from the rendered teach drive and replays through the image front
//! end (docs/scenarios.md, method.md §11).

use super::checks::positive;
use crate::memory::image_error::ImageErrorForm;
use crate::sim::error::SimError;
use serde::{Deserialize, Serialize};

/// What the camera delivers to the estimator.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VisionSource {
    /// Scene points projected and matched by their index, Gaussian pixel noise.
    #[default]
    Points,
    /// Rendered images of the `[world]`, features tracked, RANSAC on.
    Pixels,
}

/// The `[vision]` section; every field has a default.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisionSection {
    /// Where the measurements come from.
    pub source: VisionSource,
    /// Pixels: teach takes a new key image when fewer than this fraction of the last key's
    /// features are still tracked [-].
    pub min_tracked_fraction: f64,
    /// Pixels: a frame whose tracks are fewer counts as a frame with too few tracks (metrics).
    pub min_tracks: usize,
    /// Pixels: near the end of a segment also measure against the next target and send it
    /// (method.md §11).
    pub next_target: bool,
    /// Pixels: the image error the replay reports, `paper` ((19)), `common_features` ((19) with
    /// consecutive frames compared on their common features) or `derotated` (the same with the
    /// rotation about the vertical removed); method.md §11.
    pub image_error: ImageErrorForm,
}

impl Default for VisionSection {
    fn default() -> Self {
        Self {
            source: VisionSource::Points,
            min_tracked_fraction: 0.6,
            min_tracks: 20,
            next_target: true,
            image_error: ImageErrorForm::Paper,
        }
    }
}

impl VisionSection {
    /// Whether the run replays from pixels.
    pub fn pixels(&self) -> bool {
        self.source == VisionSource::Pixels
    }

    /// Checks the values; errors name the file (`origin`) and the field.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        positive(
            origin,
            "vision.min_tracked_fraction",
            self.min_tracked_fraction,
        )?;
        if self.min_tracked_fraction >= 1.0 {
            return Err(SimError::field(
                origin,
                "vision.min_tracked_fraction",
                format!("= {} must be < 1", self.min_tracked_fraction),
            ));
        }
        Ok(())
    }
}
