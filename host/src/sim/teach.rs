//! The teach phase: key images rendered once along the path (with their own noise) and the plan,
//! m_ki per segment from the key images alone (SPEC 3.3).

use super::error::SimError;
use super::measure::MIN_POINTS;
use super::path::Path;
use super::pose::Pose;
use super::render::{render, Frame};
use super::scene::Scene;
use crate::camera::Camera;
use crate::geometry::measurement::key_rotation_rad;
use crate::geometry::{key_curvature_m_ki, MeasurementOptions, Ray};
use rand::Rng;
use vpf_protocol::Segment;

/// One key image of the visual memory.
#[derive(Clone, Debug, PartialEq)]
pub struct KeyImage {
    /// Arc length along the taught path [m].
    pub s_m: f64,
    /// True pose where it was taken.
    pub pose: Pose,
    /// The image.
    pub frame: Frame,
}

impl KeyImage {
    /// The key image taken at arc length `s_m` of `path` (camera at `camera_height_m`, pixel
    /// noise `sigma_px`).
    pub fn take<R: Rng>(
        path: &Path,
        scene: &Scene,
        camera: &Camera,
        camera_height_m: f64,
        s_m: f64,
        sigma_px: f64,
        rng: &mut R,
    ) -> Self {
        let pose = path.pose_at(s_m);
        Self {
            s_m,
            pose,
            frame: render(camera, scene, &pose, camera_height_m, sigma_px, rng),
        }
    }
}

/// The visual memory and the plan built from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Memory {
    /// Key images, key 0 at the start of the path.
    pub keys: Vec<KeyImage>,
    /// Segments 1..N-1 (segment i ends at key i) with m_ki.
    pub segments: Vec<Segment>,
}

/// Rays of the points seen in every one of `frames`, in the same order for each frame, and the
/// indices of those points.
pub fn common_rays(frames: &[&Frame]) -> (Vec<usize>, Vec<Vec<Ray>>) {
    let n = frames.iter().map(|f| f.rays.len()).min().unwrap_or(0);
    let ids: Vec<usize> = (0..n)
        .filter(|&j| frames.iter().all(|f| f.rays[j].is_some()))
        .collect();
    let rays = frames
        .iter()
        .map(|f| ids.iter().filter_map(|&j| f.rays[j]).collect())
        .collect();
    (ids, rays)
}

/// Pixels of the points seen in both frames: (current, target).
pub fn common_pixels(current: &Frame, target: &Frame) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    current
        .pixels
        .iter()
        .zip(&target.pixels)
        .filter_map(|(c, t)| Some(((*c)?, (*t)?)))
        .unzip()
}

/// Renders the key images at arc lengths `key_s_m` and computes m_ki of every segment: the TT
/// form T221/T223 of (I_i, I_(i-2), I_(i-1)) from the second segment on, the EG form e_cx of
/// (I_0, I_1) for the first (SPEC 3.3).
#[allow(clippy::too_many_arguments)]
pub fn teach<R: Rng>(
    path: &Path,
    scene: &Scene,
    camera: &Camera,
    camera_height_m: f64,
    key_s_m: &[f64],
    sigma_px: f64,
    tt_options: &MeasurementOptions,
    eg_options: &MeasurementOptions,
    rng: &mut R,
) -> Result<Memory, SimError> {
    if key_s_m.len() < 2 {
        return Err(SimError::Plan("at least two key images are needed".into()));
    }
    let keys: Vec<KeyImage> = key_s_m
        .iter()
        .map(|&s| KeyImage::take(path, scene, camera, camera_height_m, s, sigma_px, rng))
        .collect();
    let last = keys.len() - 1;
    let mut segments = Vec::with_capacity(last);
    for i in 1..=last {
        let views: Vec<&Frame> = if i >= 2 {
            vec![&keys[i].frame, &keys[i - 1].frame, &keys[i - 2].frame]
        } else {
            vec![&keys[i].frame, &keys[i - 1].frame]
        };
        let (ids, r) = common_rays(&views);
        if ids.len() < MIN_POINTS + usize::from(i < 2) {
            return Err(SimError::Plan(format!(
                "m_ki of segment {i}: only {} points are seen in the key images it uses",
                ids.len()
            )));
        }
        let m_ki = if i >= 2 {
            key_curvature_m_ki(&r[0], &r[1], Some(&r[2]), tt_options)
        } else {
            key_curvature_m_ki(&r[0], &r[1], None, eg_options)
        }
        .map_err(|e| SimError::Plan(format!("m_ki of segment {i}: {e}")))?;
        // Heading change I_(i-1) -> I_i from the pair's essential matrix (KeyRotation feedforward).
        let rotation_rad = key_rotation_rad(&r[1], &r[0], eg_options)
            .map_err(|e| SimError::Plan(format!("key rotation of segment {i}: {e}")))?;
        let index = u16::try_from(i)
            .map_err(|_| SimError::Plan(format!("too many key images ({})", keys.len())))?;
        segments.push(Segment {
            index,
            m_ki: m_ki as f32,
            // Teach odometry along the taught path.
            taught_distance_m: (keys[i].s_m - keys[i - 1].s_m) as f32,
            rotation_rad: rotation_rad as f32,
            last: i == last,
        });
    }
    Ok(Memory { keys, segments })
}

/// True m_ki of the segment ending at key i (for checks): tan of the bearing of key i seen from
/// key i-1 in key i-1's frame, t_x / t_y (SPEC 3.3).
pub fn true_m_ki(from: &Pose, to: &Pose) -> f64 {
    let (t_x, t_y) = from.local_of(to);
    t_x / t_y
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn noise_free_m_ki_matches_the_key_geometry() {
        let path = Path::paper_loop();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let s = path.key_positions(&mut rng, 1.42, 1.6, 36).unwrap();
        let opts = MeasurementOptions::default();
        let mem = teach(
            &path,
            &Scene::paper(),
            &Camera::paper_paracatadioptric_6_2(),
            0.0,
            &s,
            0.0,
            &opts,
            &opts,
            &mut rng,
        )
        .unwrap();
        assert_eq!(mem.keys.len(), 36);
        assert_eq!(mem.segments.len(), 35);
        assert!(mem.segments[34].last && !mem.segments[0].last);
        for seg in &mem.segments {
            let i = usize::from(seg.index);
            let truth = true_m_ki(&mem.keys[i - 1].pose, &mem.keys[i].pose);
            // Bearing sign: a chord turning left (key i to the left of i-1's heading) has m_ki < 0.
            assert!(
                (f64::from(seg.m_ki) - truth).abs() < 1e-4,
                "segment {i}: {} vs {truth}",
                seg.m_ki
            );
        }
        // The U-turn (R 2 m, chord ~1.5 m) has |m_ki| ~ s / 2R ~ 0.38.
        let max = mem
            .segments
            .iter()
            .map(|s| s.m_ki.abs())
            .fold(0.0f32, f32::max);
        assert!(max > 0.3 && max < 0.5, "{max}");
    }

    #[test]
    fn common_rays_keeps_points_seen_everywhere() {
        let mk = |seen: &[bool]| Frame {
            pixels: seen.iter().map(|&s| s.then_some([1.0, 2.0])).collect(),
            rays: seen
                .iter()
                .map(|&s| s.then(|| Ray::new(0.0, -1.0, 0.0)))
                .collect(),
        };
        let a = mk(&[true, false, true, true]);
        let b = mk(&[true, true, false, true]);
        let (ids, rays) = common_rays(&[&a, &b]);
        assert_eq!(ids, vec![0, 3]);
        assert_eq!(rays[0].len(), 2);
        let (c, t) = common_pixels(&a, &b);
        assert_eq!((c.len(), t.len()), (2, 2));
    }
}
