//! Teaching a route from an image sequence: key images picked as the paper does (a new key image
//! when the features still tracked from the last key fall below a fraction of its features, or when
//! a spacing bound is reached), their features and matches, and each segment's m_ki (method.md §3.3)
//! and taught spacing. `vpf teach` and the scenarios built from pixels both call [`teach`].

use super::{KeyImage, SegmentInfo, VisualMemory};
use crate::camera::{Camera, CameraConfig};
use crate::geometry::ransac::RansacOptions;
use crate::geometry::{key_curvature_m_ki, EstimatorKind, MeasurementOptions, Ray};
use crate::vision::affine::{refine, AffineOptions};
use crate::vision::corners::{detect_corners, CornerOptions};
use crate::vision::frontend::{rad_per_px, RANSAC_THRESHOLD_PX};
use crate::vision::lk::{track, LkOptions};
use crate::vision::pyramid::{Pyramid, DEFAULT_LEVELS};
use image::GrayImage;

/// Settings of key-image selection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeachOptions {
    /// Corner detector of the key images.
    pub corners: CornerOptions,
    /// Tracker between frames.
    pub lk: LkOptions,
    /// A new key image when fewer than this fraction of the last key's features are still tracked.
    pub min_tracked_fraction: f64,
    /// A new key image at the latest after this many frames.
    pub max_spacing_frames: usize,
    /// A new key image at the latest after this distance by odometry [m] (when there is odometry).
    pub max_spacing_m: Option<f64>,
    /// Affine refinement of the key-to-key matches; `None` (the default) keeps the tracker's
    /// result. With it on and the planar-motion tensor, `paper-6.4-pixels` seed 2 lost every
    /// measurement from its fourth key on (the cause is not found; method.md §11), so it is off.
    pub affine: Option<AffineOptions>,
}

impl Default for TeachOptions {
    fn default() -> Self {
        TeachOptions {
            corners: CornerOptions::default(),
            lk: LkOptions::default(),
            min_tracked_fraction: 0.6,
            max_spacing_frames: 100,
            max_spacing_m: None,
            affine: None,
        }
    }
}

/// One frame of the teach sequence.
#[derive(Clone, Debug, PartialEq)]
pub struct TeachFrame {
    /// Its name (the file name).
    pub name: String,
    /// The image.
    pub image: GrayImage,
    /// Distance driven since the first frame by odometry [m], if known.
    pub odometry_m: Option<f64>,
}

/// Why teaching failed.
#[derive(Clone, Debug, PartialEq)]
pub enum TeachError {
    /// A frame could not be read (the reader's message names it).
    Frame(String),
    /// A frame's size is not the camera's.
    FrameSize {
        /// The frame's name.
        name: String,
    },
    /// Fewer than two key images: the sequence is too short or does not move.
    TooFewKeys,
    /// m_ki of a segment could not be estimated from the key images.
    Curvature {
        /// The segment's target key.
        target_key: usize,
        /// The estimator's reason.
        reason: String,
    },
    /// The calibration is not a valid camera.
    Calibration(String),
}

impl std::fmt::Display for TeachError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TeachError::Frame(m) => f.write_str(m),
            TeachError::FrameSize { name } => write!(f, "{name}: not the calibration's image size"),
            TeachError::TooFewKeys => {
                f.write_str("fewer than 2 key images: the sequence is too short or does not move")
            }
            TeachError::Curvature { target_key, reason } => {
                write!(
                    f,
                    "m_ki of the segment ending at key {target_key}: {reason}"
                )
            }
            TeachError::Calibration(m) => write!(f, "calibration: {m}"),
        }
    }
}

impl std::error::Error for TeachError {}

/// Features of the last key image tracked through the sequence.
struct Tracks {
    /// (index in the key's features, position in the last frame).
    alive: Vec<(usize, [f64; 2])>,
    /// Features of the key.
    key_features: usize,
}

/// Picks the key images of `frames` (in sequence order) and builds the memory. `progress` is
/// called with the index of each frame done.
pub fn teach<E: std::fmt::Display>(
    calibration: CameraConfig,
    frames: impl IntoIterator<Item = Result<TeachFrame, E>>,
    options: &TeachOptions,
    mut progress: impl FnMut(usize),
) -> Result<VisualMemory, TeachError> {
    let camera =
        Camera::from_config(&calibration).map_err(|e| TeachError::Calibration(e.to_string()))?;
    let mut keys: Vec<KeyImage> = Vec::new();
    let mut key_pyramid: Option<Pyramid> = None;
    let mut last: Option<(Pyramid, TeachFrame, usize)> = None;
    let mut tracks = Tracks {
        alive: Vec::new(),
        key_features: 0,
    };
    for (index, frame) in frames.into_iter().enumerate() {
        let frame = frame.map_err(|e| TeachError::Frame(e.to_string()))?;
        if frame.image.dimensions() != (camera.width_px(), camera.height_px()) {
            return Err(TeachError::FrameSize { name: frame.name });
        }
        let pyramid = Pyramid::build(&frame.image, DEFAULT_LEVELS);
        let Some((last_pyr, _, _)) = &last else {
            let features = detect_corners(&frame.image, &options.corners, &[]);
            tracks = Tracks {
                alive: features.iter().copied().enumerate().collect(),
                key_features: features.len(),
            };
            keys.push(key_of(&frame, index, features, Vec::new()));
            key_pyramid = Some(pyramid.clone());
            last = Some((pyramid, frame, index));
            progress(index);
            continue;
        };
        let points: Vec<[f64; 2]> = tracks.alive.iter().map(|a| a.1).collect();
        let moved = track(last_pyr, &pyramid, &points, None, &options.lk)
            .map_err(|e| TeachError::Frame(format!("{}: {e}", frame.name)))?;
        tracks.alive = tracks
            .alive
            .iter()
            .zip(moved)
            .filter_map(|((i, _), q)| q.map(|q| (*i, q)))
            .collect();
        let key = keys
            .last()
            .map_or((0, None), |k| (k.frame_index, k.odometry_m));
        let fraction = tracks.alive.len() as f64 / tracks.key_features.max(1) as f64;
        let frames_since = index - key.0;
        let odometry_since = match (frame.odometry_m, key.1) {
            (Some(a), Some(b)) => Some(a - b),
            _ => None,
        };
        let new_key = fraction < options.min_tracked_fraction
            || frames_since >= options.max_spacing_frames
            || matches!((odometry_since, options.max_spacing_m), (Some(d), Some(m)) if d >= m);
        if new_key {
            if let Some(kp) = &key_pyramid {
                let (features, matches) =
                    new_key_features(kp, &pyramid, &frame.image, &keys, &tracks, options);
                tracks = Tracks {
                    alive: features.iter().copied().enumerate().collect(),
                    key_features: features.len(),
                };
                keys.push(key_of(&frame, index, features, matches));
            }
            key_pyramid = Some(pyramid.clone());
        }
        last = Some((pyramid, frame, index));
        progress(index);
    }
    // The route ends at the last frame: it is the last key image unless it already is one.
    if let (Some((pyr, frame, index)), Some(kp)) = (&last, &key_pyramid) {
        if keys.last().is_some_and(|k| k.frame_index < *index) {
            let (features, matches) =
                new_key_features(kp, pyr, &frame.image, &keys, &tracks, options);
            keys.push(key_of(frame, *index, features, matches));
        }
    }
    if keys.len() < 2 {
        return Err(TeachError::TooFewKeys);
    }
    let segments = segments_of(&camera, &keys)?;
    Ok(VisualMemory {
        calibration,
        keys,
        segments,
    })
}

fn key_of(
    frame: &TeachFrame,
    index: usize,
    features: Vec<[f64; 2]>,
    matches: Vec<[usize; 2]>,
) -> KeyImage {
    KeyImage {
        image: frame.image.clone(),
        source: frame.name.clone(),
        frame_index: index,
        odometry_m: frame.odometry_m,
        features,
        matches,
    }
}

/// The features of a new key image: the tracks arriving from the last key (re-tracked from the key
/// image itself, seeded by the tracked positions, so the matches carry no drift; where the motion
/// since the key is too large for that, the frame-to-frame track is kept), then fresh corners.
fn new_key_features(
    key_pyramid: &Pyramid,
    pyramid: &Pyramid,
    image: &GrayImage,
    keys: &[KeyImage],
    tracks: &Tracks,
    options: &TeachOptions,
) -> (Vec<[f64; 2]>, Vec<[usize; 2]>) {
    let Some(prev) = keys.last() else {
        return (Vec::new(), Vec::new());
    };
    let origin: Vec<[f64; 2]> = tracks
        .alive
        .iter()
        .filter_map(|(i, _)| prev.features.get(*i).copied())
        .collect();
    let seeds: Vec<[f64; 2]> = tracks.alive.iter().map(|a| a.1).collect();
    let direct = track(key_pyramid, pyramid, &origin, Some(&seeds), &options.lk)
        .unwrap_or_else(|_| vec![None; origin.len()]);
    let mut features = Vec::new();
    let mut matches = Vec::new();
    // The key-to-key matches carry the tensor's normaliser: refined under an affine window
    // (vision::affine) when asked, since the texture is scaled and sheared between the two keys.
    let (from, to) = (&key_pyramid.levels()[0], &pyramid.levels()[0]);
    for (((i, chained), q), o) in tracks.alive.iter().zip(direct).zip(&origin) {
        let q = q.or(Some(*chained)).map(|q| {
            options
                .affine
                .and_then(|a| refine(from, to, *o, q, &a))
                .unwrap_or(q)
        });
        if let Some(q) = q {
            matches.push([features.len(), *i]);
            features.push(q);
        }
    }
    let room = CornerOptions {
        max_corners: options.corners.max_corners.saturating_sub(features.len()),
        ..options.corners
    };
    let fresh = detect_corners(image, &room, &features);
    features.extend(fresh);
    (features, matches)
}

/// Rays of matched features in keys (target, previous[, second previous]).
fn chained_rays(camera: &Camera, keys: &[KeyImage], target: usize, depth: usize) -> Vec<Vec<Ray>> {
    let mut out = vec![Vec::new(); depth];
    let Some(t) = keys.get(target) else {
        return out;
    };
    'feature: for [a, b] in &t.matches {
        let mut pixels = vec![t.features[*a]];
        let mut idx = *b;
        for d in 1..depth {
            let Some(k) = keys.get(target - d) else {
                continue 'feature;
            };
            let Some(p) = k.features.get(idx) else {
                continue 'feature;
            };
            pixels.push(*p);
            if d + 1 < depth {
                match k.matches.iter().find(|m| m[0] == idx) {
                    Some(m) => idx = m[1],
                    None => continue 'feature,
                }
            }
        }
        let rays: Option<Vec<Ray>> = pixels.iter().map(|p| camera.lift(*p)).collect();
        if let Some(rays) = rays {
            for (o, r) in out.iter_mut().zip(rays) {
                o.push(r);
            }
        }
    }
    out
}

/// m_ki and spacing of every segment: the TT form from the triplet (I_i, I_(i-2), I_(i-1)) where
/// it has enough common features, else the EG form from (I_(i-1), I_i). The tensor is fitted with
/// the 5 parameters of planar motion, as the replay's (method.md §3.2, §11): the 12-element linear
/// fit gave single segments of a forward camera an m_ki of 0.18 where the arc's is -0.01, and the
/// feedforward (17) turned the robot away by 0.25 rad over that segment.
fn segments_of(camera: &Camera, keys: &[KeyImage]) -> Result<Vec<SegmentInfo>, TeachError> {
    let opts = MeasurementOptions {
        estimator: EstimatorKind::PlanarMotion,
        ransac: Some(RansacOptions {
            threshold_rad: RANSAC_THRESHOLD_PX * rad_per_px(camera),
            max_iterations: 1000,
            ..RansacOptions::default()
        }),
    };
    (1..keys.len())
        .map(|i| {
            let tt = (i >= 2)
                .then(|| chained_rays(camera, keys, i, 3))
                .filter(|r| r[0].len() >= 12)
                .and_then(|r| key_curvature_m_ki(&r[0], &r[1], Some(&r[2]), &opts).ok());
            let m_ki = match tt {
                Some(m) => m,
                None => {
                    let r = chained_rays(camera, keys, i, 2);
                    key_curvature_m_ki(&r[0], &r[1], None, &opts).map_err(|e| {
                        TeachError::Curvature {
                            target_key: i,
                            reason: e.to_string(),
                        }
                    })?
                }
            };
            let spacing_m = match (keys[i].odometry_m, keys[i - 1].odometry_m) {
                (Some(a), Some(b)) => Some((a - b).abs()),
                _ => None,
            };
            Ok(SegmentInfo {
                target_key: i,
                m_ki,
                spacing_m,
                spacing_frames: keys[i].frame_index - keys[i - 1].frame_index,
            })
        })
        .collect()
}
