//! The teach phase: key images rendered once along the path (with their own noise), the teach
//! drive's wheel odometry (the taught key spacings) and the plan, m_ki per segment from the key
//! images alone (method.md §3.3).

use super::error::SimError;
use super::measure::MIN_POINTS;
use super::path::Path;
use super::pose::{wrap_angle, Pose};
use super::render::{render, Frame};
use super::scene::Scene;
use crate::camera::Camera;
use crate::geometry::measurement::key_rotation_rad;
use crate::geometry::{key_curvature_m_ki, MeasurementOptions, Ray};
use rand::Rng;
use rand_distr::StandardNormal;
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

/// Seed stream of the teach odometry's noise; the number is in the run's table of streams.
pub use super::run::STREAM_ODOMETRY;

/// Distance over which a wheel's random walk reaches `noise_fraction` metres [m].
const WALK_UNIT_M: f64 = 1.0;

/// The teach drive's wheel odometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryModel {
    /// Standard deviation of each wheel's distance scale error, drawn once per run [-]; and of
    /// each wheel's distance random walk after 1 m driven [m per sqrt(m), i.e. sqrt(m)]: after
    /// L metres the walk's standard deviation is `noise_fraction * sqrt(L * 1 m)`, whatever the
    /// path's sample step.
    pub noise_fraction: f64,
    /// Drift of the odometry heading per metre driven [rad/m].
    pub heading_drift_radpm: f64,
    /// Track width b of the robot [m].
    pub track_width_m: f64,
}

impl OdometryModel {
    /// Exact odometry: no noise, no drift.
    pub const fn exact(track_width_m: f64) -> Self {
        Self {
            noise_fraction: 0.0,
            heading_drift_radpm: 0.0,
            track_width_m,
        }
    }
}

/// What the teach odometry read when a key image was taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OdometryReading {
    /// Distance driven since key 0, by odometry [m].
    pub distance_m: f64,
    /// Odometry pose, integrated from key 0's true pose (with the heading drift).
    pub pose: Pose,
}

/// Integrates the wheel odometry of a drive along `path` and reads it at the arc lengths
/// `key_s_m` (increasing). The true wheel increments follow the path's heading change over each
/// sample step: d_left = ds - b dphi / 2, d_right = ds + b dphi / 2. Each wheel's measured
/// increment is d (1 + e_wheel) + n, e_wheel ~ N(0, noise_fraction) drawn once, n ~ N(0,
/// noise_fraction sqrt(|d| * 1 m)) per step: a random walk of standard deviation noise_fraction
/// sqrt(L * 1 m) after L metres of the wheel, independent of the sample step. Then ds = (d_left +
/// d_right) / 2, dphi = (d_right - d_left) / b plus the heading drift times ds. `rng` is the
/// odometry's own stream ([`STREAM_ODOMETRY`]).
pub fn integrate_odometry<R: Rng>(
    path: &Path,
    key_s_m: &[f64],
    model: &OdometryModel,
    rng: &mut R,
) -> Vec<OdometryReading> {
    let scale_left = 1.0 + model.noise_fraction * rng.sample::<f64, _>(StandardNormal);
    let scale_right = 1.0 + model.noise_fraction * rng.sample::<f64, _>(StandardNormal);
    integrate_with_scales(path, key_s_m, model, [scale_left, scale_right], rng)
}

/// [`integrate_odometry`] with the wheels' distance scales `[left, right]` given.
fn integrate_with_scales<R: Rng>(
    path: &Path,
    key_s_m: &[f64],
    model: &OdometryModel,
    [scale_left, scale_right]: [f64; 2],
    rng: &mut R,
) -> Vec<OdometryReading> {
    // Random-walk increment of a wheel that truly moved `d_m` [m].
    let mut walk = |d_m: f64| -> f64 {
        model.noise_fraction
            * (d_m.abs() * WALK_UNIT_M).sqrt()
            * rng.sample::<f64, _>(StandardNormal)
    };
    let b = model.track_width_m;
    let start = key_s_m.first().map_or(0.0, |&s| s);
    let mut pose = path.pose_at(start);
    let mut distance_m = 0.0;
    let mut readings = Vec::with_capacity(key_s_m.len());
    let mut s = start;
    let step = path.step_m();
    for &key_s in key_s_m {
        while s < key_s {
            let next = (s + step).min(key_s);
            let ds_true = next - s;
            let dphi_true = wrap_angle(path.heading_at(next) - path.heading_at(s));
            let left_true = ds_true - 0.5 * b * dphi_true;
            let right_true = ds_true + 0.5 * b * dphi_true;
            let left = left_true * scale_left + walk(left_true);
            let right = right_true * scale_right + walk(right_true);
            let ds = 0.5 * (left + right);
            let dphi = (right - left) / b + model.heading_drift_radpm * ds.abs();
            // Midpoint heading; forward is (-sin phi, cos phi) (1).
            let phi_mid = pose.phi_rad + 0.5 * dphi;
            pose = Pose::new(
                pose.x_m - ds * phi_mid.sin(),
                pose.y_m + ds * phi_mid.cos(),
                pose.phi_rad + dphi,
            );
            distance_m += ds;
            s = next;
        }
        readings.push(OdometryReading { distance_m, pose });
    }
    readings
}

/// The visual memory and the plan built from it.
#[derive(Clone, Debug, PartialEq)]
pub struct Memory {
    /// Key images, key 0 at the start of the path.
    pub keys: Vec<KeyImage>,
    /// Segments 1..N-1 (segment i ends at key i) with m_ki.
    pub segments: Vec<Segment>,
    /// The teach odometry at each key image (one per key); the taught spacings come from it.
    pub odometry: Vec<OdometryReading>,
}

impl Memory {
    /// Mean taught key spacing (teach odometry) [m]; `None` without segments.
    pub fn mean_taught_spacing_m(&self) -> Option<f64> {
        let n = self.segments.len();
        (n > 0).then(|| {
            self.segments
                .iter()
                .map(|s| f64::from(s.taught_distance_m))
                .sum::<f64>()
                / n as f64
        })
    }
}

/// The teach drive: where the key images are taken and how they and the odometry are made.
#[derive(Clone, Copy, Debug)]
pub struct TeachDrive<'a> {
    /// The taught path.
    pub path: &'a Path,
    /// The scene.
    pub scene: &'a Scene,
    /// The camera.
    pub camera: &'a Camera,
    /// Height of the camera centre above the ground [m].
    pub camera_height_m: f64,
    /// Arc lengths of the key images [m], increasing.
    pub key_s_m: &'a [f64],
    /// Pixel noise of the key images [px].
    pub key_sigma_px: f64,
    /// The wheel odometry.
    pub odometry: OdometryModel,
}

/// Rays of the points seen in every one of `frames`, in the same order for each frame, and the
/// identities of those points (a merge of the frames' increasing identities).
pub fn common_rays(frames: &[&Frame]) -> (Vec<u64>, Vec<Vec<Ray>>) {
    let Some((first, rest)) = frames.split_first() else {
        return (Vec::new(), Vec::new());
    };
    let mut cursors = vec![0usize; rest.len()];
    let mut ids = Vec::new();
    let mut at: Vec<Vec<usize>> = vec![Vec::new(); frames.len()];
    'points: for (j0, &id) in first.ids.iter().enumerate() {
        for (f, cursor) in rest.iter().zip(cursors.iter_mut()) {
            while *cursor < f.ids.len() && f.ids[*cursor] < id {
                *cursor += 1;
            }
            if f.ids.get(*cursor) != Some(&id) {
                continue 'points;
            }
        }
        ids.push(id);
        at[0].push(j0);
        for (k, cursor) in cursors.iter().enumerate() {
            at[k + 1].push(*cursor);
        }
    }
    let rays = frames
        .iter()
        .zip(&at)
        .map(|(f, js)| js.iter().map(|&j| f.rays[j]).collect())
        .collect();
    (ids, rays)
}

/// Pixels of the points seen in both frames: (current, target).
pub fn common_pixels(current: &Frame, target: &Frame) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
    let (mut c, mut t) = (Vec::new(), Vec::new());
    let mut k = 0;
    for (j, id) in current.ids.iter().enumerate() {
        while k < target.ids.len() && target.ids[k] < *id {
            k += 1;
        }
        if target.ids.get(k) == Some(id) {
            c.push(current.pixels[j]);
            t.push(target.pixels[k]);
        }
    }
    (c, t)
}

/// Renders the key images of `drive`, reads the teach odometry at each and computes m_ki of every
/// segment: the TT form T221/T223 of (I_i, I_(i-2), I_(i-1)) from the second segment on, the EG
/// form e_cx of (I_0, I_1) for the first (method.md §3.3). The taught distance of a segment is the
/// odometry's distance between its two key images. `key_noise` feeds the key images' pixel noise,
/// `odometry_noise` the odometry ([`STREAM_ODOMETRY`]).
pub fn teach<R: Rng, O: Rng>(
    drive: &TeachDrive<'_>,
    tt_options: &MeasurementOptions,
    eg_options: &MeasurementOptions,
    key_noise: &mut R,
    odometry_noise: &mut O,
) -> Result<Memory, SimError> {
    let key_s_m = drive.key_s_m;
    if key_s_m.len() < 2 {
        return Err(SimError::Plan {
            segment: 0,
            problem: "at least two key images are needed".into(),
        });
    }
    let keys: Vec<KeyImage> = key_s_m
        .iter()
        .map(|&s| {
            KeyImage::take(
                drive.path,
                drive.scene,
                drive.camera,
                drive.camera_height_m,
                s,
                drive.key_sigma_px,
                key_noise,
            )
        })
        .collect();
    let odometry = integrate_odometry(drive.path, key_s_m, &drive.odometry, odometry_noise);
    let last_key = keys.len() - 1;
    let mut segments = Vec::with_capacity(last_key);
    for i in 1..=last_key {
        let plan_err = |problem: String| SimError::Plan {
            segment: i,
            problem,
        };
        // Views in the order target I_i, previous I_(i-1), second previous I_(i-2).
        let views: Vec<&Frame> = if i >= 2 {
            vec![&keys[i].frame, &keys[i - 1].frame, &keys[i - 2].frame]
        } else {
            vec![&keys[i].frame, &keys[i - 1].frame]
        };
        let (common_ids, rays) = common_rays(&views);
        if common_ids.len() < MIN_POINTS + usize::from(i < 2) {
            return Err(plan_err(format!(
                "m_ki: only {} points are seen in the key images it uses",
                common_ids.len()
            )));
        }
        let (target, previous) = (&rays[0], &rays[1]);
        let second_previous = rays.get(2).map(Vec::as_slice);
        let options = if second_previous.is_some() {
            tt_options
        } else {
            eg_options
        };
        let m_ki = key_curvature_m_ki(target, previous, second_previous, options)
            .map_err(|e| plan_err(format!("m_ki: {e}")))?;
        // Heading change I_(i-1) -> I_i from the pair's essential matrix (KeyRotation feedforward).
        let rotation_rad = key_rotation_rad(previous, target, eg_options)
            .map_err(|e| plan_err(format!("key rotation: {e}")))?;
        let index = u16::try_from(i)
            .map_err(|_| plan_err(format!("too many key images ({})", keys.len())))?;
        segments.push(Segment {
            index,
            m_ki: m_ki as f32,
            taught_distance_m: (odometry[i].distance_m - odometry[i - 1].distance_m) as f32,
            rotation_rad: rotation_rad as f32,
            last: i == last_key,
        });
    }
    Ok(Memory {
        keys,
        segments,
        odometry,
    })
}

/// True m_ki of the segment ending at key i (for checks): tan of the bearing of key i seen from
/// key i-1 in key i-1's frame, t_x / t_y (method.md §3.3).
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
        let (scene, camera) = (Scene::paper(), Camera::paper_paracatadioptric_6_2());
        let drive = TeachDrive {
            path: &path,
            scene: &scene,
            camera: &camera,
            camera_height_m: 0.0,
            key_s_m: &s,
            key_sigma_px: 0.0,
            odometry: OdometryModel::exact(0.3),
        };
        let mem = teach(&drive, &opts, &opts, &mut rng.clone(), &mut rng).unwrap();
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
        let mk = |seen: &[bool]| {
            let pixels: Vec<_> = seen.iter().map(|&s| s.then_some([1.0, 2.0])).collect();
            let rays: Vec<_> = seen
                .iter()
                .map(|&s| s.then(|| Ray::new(0.0, -1.0, 0.0)))
                .collect();
            Frame::from_dense(&pixels, &rays)
        };
        let a = mk(&[true, false, true, true]);
        let b = mk(&[true, true, false, true]);
        let (ids, rays) = common_rays(&[&a, &b]);
        assert_eq!(ids, vec![0, 3]);
        assert_eq!(rays[0].len(), 2);
        let (c, t) = common_pixels(&a, &b);
        assert_eq!((c.len(), t.len()), (2, 2));
    }

    /// Relative errors of the taught distances against the true key spacings.
    fn odometry_errors(noise: f64, seed: u64) -> Vec<f64> {
        let path = Path::paper_loop();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let s = path.key_positions(&mut rng, 1.42, 1.6, 36).unwrap();
        let model = OdometryModel {
            noise_fraction: noise,
            ..OdometryModel::exact(0.3)
        };
        let mut odo_rng = ChaCha8Rng::seed_from_u64(seed);
        odo_rng.set_stream(STREAM_ODOMETRY);
        let r = integrate_odometry(&path, &s, &model, &mut odo_rng);
        assert_eq!(r.len(), s.len());
        (1..s.len())
            .map(|i| {
                let truth = s[i] - s[i - 1];
                (r[i].distance_m - r[i - 1].distance_m - truth) / truth
            })
            .collect()
    }

    #[test]
    fn exact_odometry_gives_the_arc_lengths_and_the_path() {
        let errors = odometry_errors(0.0, 3);
        assert!(errors.iter().all(|e| e.abs() < 1e-6), "{errors:?}");
        // The integrated pose follows the path too (midpoint rule on 1 cm steps).
        let path = Path::paper_loop();
        let s = [0.0, 10.0, 30.0, 50.0];
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let r = integrate_odometry(&path, &s, &OdometryModel::exact(0.3), &mut rng);
        for (reading, &s_m) in r.iter().zip(&s) {
            let truth = path.pose_at(s_m);
            let d = (reading.pose.x_m - truth.x_m).hypot(reading.pose.y_m - truth.y_m);
            assert!(d < 1e-3, "at {s_m} m: {d} m");
        }
    }

    #[test]
    fn noisy_odometry_is_off_by_about_the_noise_fraction_and_reproducible() {
        // Per-wheel scale errors of std 1 % give a distance scale error of std 0.71 %; the RMS
        // over seeds of the total's relative error must be near that (it would be 0 with the
        // noise ignored and about 7 % with it ten times too big). The random walk adds only
        // 0.01 / sqrt(2 L), about 0.1 % over the ~50 m route.
        let seeds = 1..=40u64;
        let n = seeds.clone().count() as f64;
        let rms = (seeds
            .map(|seed| {
                let e = odometry_errors(0.01, seed);
                let mean = e.iter().sum::<f64>() / e.len() as f64;
                mean * mean
            })
            .sum::<f64>()
            / n)
            .sqrt();
        assert!(rms > 0.004 && rms < 0.012, "rms relative error {rms}");
        assert_eq!(odometry_errors(0.01, 7), odometry_errors(0.01, 7));
        assert_ne!(odometry_errors(0.01, 7), odometry_errors(0.01, 8));
    }

    /// Standard deviation over seeds of the odometry distance after 5 m of a straight path
    /// sampled every `step_m`, the wheel scale errors removed (only the random walk left).
    fn walk_spread_m(step_m: f64) -> f64 {
        let path = Path::from_points(&[[0.0, 0.0], [0.0, 6.0]], step_m, 0.05).unwrap();
        let model = OdometryModel {
            noise_fraction: 0.01,
            ..OdometryModel::exact(0.3)
        };
        let runs = 300;
        let errors: Vec<f64> = (0..runs)
            .map(|seed| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let r = integrate_with_scales(&path, &[0.0, 5.0], &model, [1.0, 1.0], &mut rng);
                r[1].distance_m - 5.0
            })
            .collect();
        let mean = errors.iter().sum::<f64>() / runs as f64;
        (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (runs - 1) as f64).sqrt()
    }

    #[test]
    fn odometry_random_walk_does_not_depend_on_the_sample_step() {
        // Each wheel walks 0.01 sqrt(5) m after 5 m, the mean of the two 0.01 sqrt(5 / 2) =
        // 1.58 cm, at any step. Noise drawn relative to each step's increment would give
        // 0.01 sqrt(5 step / 2): 0.16 cm at 1 cm steps, 0.35 cm at 5 cm.
        let expected = 0.01 * (5.0f64 / 2.0).sqrt();
        let fine = walk_spread_m(0.01);
        let coarse = walk_spread_m(0.05);
        for spread in [fine, coarse] {
            assert!(
                (spread / expected - 1.0).abs() < 0.15,
                "spread {spread} m, expected {expected} m"
            );
        }
        assert!((fine / coarse - 1.0).abs() < 0.2, "{fine} vs {coarse}");
    }

    #[test]
    fn heading_drift_turns_the_odometry_pose_only() {
        let path = Path::paper_loop();
        let s = [0.0, 5.0];
        let drift = OdometryModel {
            heading_drift_radpm: 0.01,
            ..OdometryModel::exact(0.3)
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let exact = integrate_odometry(&path, &s, &OdometryModel::exact(0.3), &mut rng);
        let drifted = integrate_odometry(&path, &s, &drift, &mut rng);
        assert!((exact[1].distance_m - drifted[1].distance_m).abs() < 1e-9);
        let turn = wrap_angle(drifted[1].pose.phi_rad - exact[1].pose.phi_rad);
        assert!((turn - 0.05).abs() < 1e-6, "{turn}");
    }
}
