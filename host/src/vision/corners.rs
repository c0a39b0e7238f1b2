//! Shi-Tomasi corners (the minimum eigenvalue of the structure tensor), spread over the image by a
//! grid so every part of the view contributes points (the `optical-flow-lk` crate's detector).

use image::GrayImage;
use optical_flow_lk::{Corner, DetectorContext, Grid};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

/// Settings of the corner detector.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CornerOptions {
    /// Most corners returned.
    pub max_corners: usize,
    /// A corner scores at least this fraction of the strongest one.
    pub quality_level: f32,
    /// Least distance between two corners [px].
    pub min_distance_px: u32,
    /// Corners closer than this to the image border are dropped [px] (the tracker's window must fit).
    pub border_px: u32,
    /// Grid columns and rows over which the corners are spread.
    pub grid: [u32; 2],
}

impl Default for CornerOptions {
    fn default() -> Self {
        CornerOptions {
            max_corners: 300,
            quality_level: 0.01,
            min_distance_px: 10,
            border_px: 12,
            grid: [8, 6],
        }
    }
}

thread_local! {
    /// The detector's buffers (gradient and score planes, candidates), kept per thread so a
    /// detection allocates nothing once the first image of a size has been seen.
    static DETECTOR: RefCell<DetectorContext> = RefCell::new(DetectorContext::new());
}

/// Corners of `image` (pixel centres, x right, y down), strongest first, at most
/// `options.max_corners`, none within `min_distance_px` of each other or of `existing`.
pub fn detect_corners(
    image: &GrayImage,
    options: &CornerOptions,
    existing: &[[f64; 2]],
) -> Vec<[f64; 2]> {
    let (w, h) = image.dimensions();
    let [cols, rows] = options.grid;
    if options.max_corners == 0 || w <= 2 * options.border_px || h <= 2 * options.border_px {
        return Vec::new();
    }
    let cells = (cols.max(1) * rows.max(1)) as usize;
    let per_cell = options.max_corners.div_ceil(cells) + 1;
    let grid = Grid {
        cols: cols.max(1),
        rows: rows.max(1),
        max_per_cell: u32::try_from(per_cell).unwrap_or(u32::MAX),
    };
    let existing: Vec<(f32, f32)> = existing
        .iter()
        .map(|p| (p[0] as f32, p[1] as f32))
        .collect();
    let b = options.border_px;
    let mut corners: Vec<Corner> = DETECTOR.with(|d| {
        d.borrow_mut()
            .detect_grid(
                image,
                grid,
                options.quality_level,
                options.min_distance_px,
                &existing,
            )
            .to_vec()
    });
    corners.retain(|c| c.x >= b && c.y >= b && c.x < w - b && c.y < h - b);
    corners.sort_by(|a, b| b.score.total_cmp(&a.score));
    corners.truncate(options.max_corners);
    corners
        .iter()
        .map(|c| [f64::from(c.x), f64::from(c.y)])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vision::tests_tracking::draw;

    #[test]
    fn corners_cover_a_textured_image_and_respect_the_settings() {
        let img = draw(1, 320, 240, 1.0, 0.0, |u, v| (u, v));
        let o = CornerOptions {
            max_corners: 120,
            ..CornerOptions::default()
        };
        let c = detect_corners(&img, &o, &[]);
        assert!(c.len() >= 100 && c.len() <= 120, "{}", c.len());
        for p in &c {
            assert!(
                p[0] >= 12.0 && p[1] >= 12.0 && p[0] < 308.0 && p[1] < 228.0,
                "{p:?}"
            );
        }
        for (i, a) in c.iter().enumerate() {
            for b in &c[i + 1..] {
                assert!((a[0] - b[0]).hypot(a[1] - b[1]) >= 9.99);
            }
        }
        // Every quarter of the image has corners.
        for (qx, qy) in [(0.0, 0.0), (160.0, 0.0), (0.0, 120.0), (160.0, 120.0)] {
            let n = c
                .iter()
                .filter(|p| (qx..qx + 160.0).contains(&p[0]) && (qy..qy + 120.0).contains(&p[1]))
                .count();
            assert!(n >= 15, "quarter ({qx}, {qy}): {n}");
        }
        // Existing points keep new corners away.
        let again = detect_corners(&img, &o, &c);
        for a in &again {
            assert!(c.iter().all(|b| (a[0] - b[0]).hypot(a[1] - b[1]) >= 9.99));
        }
        // A flat image has none.
        assert!(detect_corners(&GrayImage::new(100, 100), &o, &[]).is_empty());
        assert!(detect_corners(&GrayImage::new(20, 20), &o, &[]).is_empty());
    }
}
