//! Loading a visual memory: parse memory.json (naming the field of a shape error), then check every
//! value and every key image against the calibration.

use super::{Index, KeyImage, MemoryError, VisualMemory, FORMAT_VERSION, INDEX_FILE};
use crate::camera::Camera;
use std::path::Path;

fn invalid(file: &Path, field: String, problem: impl Into<String>) -> MemoryError {
    MemoryError::Invalid {
        file: file.to_path_buf(),
        field,
        problem: problem.into(),
    }
}

/// Reads and validates the memory in `dir`.
pub(super) fn load(dir: &Path) -> Result<VisualMemory, MemoryError> {
    let file = dir.join(INDEX_FILE);
    let text = std::fs::read_to_string(&file).map_err(|e| MemoryError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    let mut de = serde_json::Deserializer::from_str(&text);
    let index: Index =
        serde_path_to_error::deserialize(&mut de).map_err(|e| MemoryError::Parse {
            file: file.clone(),
            field: e.path().to_string(),
            message: e.inner().to_string(),
        })?;
    if index.format_version != FORMAT_VERSION {
        return Err(invalid(
            &file,
            "format_version".into(),
            format!(
                "version {} is not the supported {FORMAT_VERSION}",
                index.format_version
            ),
        ));
    }
    let camera = Camera::from_config(&index.calibration)
        .map_err(|e| invalid(&file, "calibration".into(), e.to_string()))?;
    if index.keys.len() < 2 {
        return Err(invalid(
            &file,
            "keys".into(),
            format!("{} key images; a route needs at least 2", index.keys.len()),
        ));
    }
    let mut keys: Vec<KeyImage> = Vec::with_capacity(index.keys.len());
    for (i, k) in index.keys.into_iter().enumerate() {
        let field = |name: &str| format!("keys[{i}].{name}");
        if k.image.contains(['/', '\\']) || k.image.starts_with('.') {
            return Err(invalid(
                &file,
                field("image"),
                "must be a file name inside the memory directory",
            ));
        }
        let path = dir.join(&k.image);
        let image = image::open(&path)
            .map_err(|e| MemoryError::Image {
                file: path.clone(),
                problem: format!("cannot read the key image: {e}"),
            })?
            .into_luma8();
        if image.dimensions() != (camera.width_px(), camera.height_px()) {
            return Err(MemoryError::Image {
                file: path,
                problem: format!(
                    "the image is {}x{} px, the calibration's camera {}x{}",
                    image.width(),
                    image.height(),
                    camera.width_px(),
                    camera.height_px()
                ),
            });
        }
        for (j, p) in k.features.iter().enumerate() {
            if !p.iter().all(|v| v.is_finite()) || !camera.in_image(*p) {
                return Err(invalid(
                    &file,
                    format!("keys[{i}].features[{j}]"),
                    format!("{p:?} is not a pixel of the image"),
                ));
            }
        }
        if i == 0 && !k.matches.is_empty() {
            return Err(invalid(
                &file,
                field("matches"),
                "the first key image has no previous key to match",
            ));
        }
        let previous_features = keys.last().map_or(0, |p| p.features.len());
        for (j, [a, b]) in k.matches.iter().enumerate() {
            if *a >= k.features.len() || *b >= previous_features {
                return Err(invalid(
                    &file,
                    format!("keys[{i}].matches[{j}]"),
                    format!(
                        "[{a}, {b}] is out of range ({} features here, {previous_features} in the previous key)",
                        k.features.len()
                    ),
                ));
            }
        }
        if let Some(d) = k.odometry_m {
            if !d.is_finite() {
                return Err(invalid(&file, field("odometry_m"), "not a finite distance"));
            }
        }
        if let Some(prev) = keys.last() {
            if k.frame_index <= prev.frame_index {
                return Err(invalid(
                    &file,
                    field("frame_index"),
                    "key images must come in the order of the sequence",
                ));
            }
        }
        keys.push(KeyImage {
            image,
            source: k.source,
            frame_index: k.frame_index,
            odometry_m: k.odometry_m,
            features: k.features,
            matches: k.matches,
        });
    }
    if index.segments.len() + 1 != keys.len() {
        return Err(invalid(
            &file,
            "segments".into(),
            format!(
                "{} segments for {} key images (one fewer is needed)",
                index.segments.len(),
                keys.len()
            ),
        ));
    }
    for (s, seg) in index.segments.iter().enumerate() {
        let field = |name: &str| format!("segments[{s}].{name}");
        if seg.target_key != s + 1 {
            return Err(invalid(
                &file,
                field("target_key"),
                format!("{} where {} belongs", seg.target_key, s + 1),
            ));
        }
        if !seg.m_ki.is_finite() {
            return Err(invalid(&file, field("m_ki"), "not a finite number"));
        }
        if seg.spacing_m.is_some_and(|d| !(d.is_finite() && d >= 0.0)) {
            return Err(invalid(
                &file,
                field("spacing_m"),
                "not a distance (finite, at least 0)",
            ));
        }
        if seg.spacing_frames == 0 {
            return Err(invalid(
                &file,
                field("spacing_frames"),
                "a segment spans at least one frame",
            ));
        }
    }
    Ok(VisualMemory {
        calibration: index.calibration,
        keys,
        segments: index.segments,
    })
}
