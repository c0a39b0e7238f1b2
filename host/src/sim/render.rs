//! Synthetic images: the scene points seen from a true pose through the camera, with Gaussian
//! pixel noise, lifted back to unit rays as the host would.

use super::pose::Pose;
use super::scene::Scene;
use crate::camera::Camera;
use crate::geometry::Ray;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};

/// One synthetic image: the points seen (inside the image and the model), each with its
/// identity (the simulator's feature matching), noisy pixel and lifted unit ray, identities
/// increasing. Only the points seen are kept, so an image of a large scene stays small.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    /// Identities of the points seen, increasing.
    pub ids: Vec<u64>,
    /// Noisy pixels [px], one per identity.
    pub pixels: Vec<[f64; 2]>,
    /// Unit rays of the noisy pixels, canonical frame, one per identity.
    pub rays: Vec<Ray>,
}

impl Frame {
    /// A frame from per-index optional pixels and rays (index = identity; `None`: not seen).
    pub fn from_dense(pixels: &[Option<[f64; 2]>], rays: &[Option<Ray>]) -> Self {
        let mut frame = Self::default();
        for (j, (px, ray)) in pixels.iter().zip(rays).enumerate() {
            if let (Some(px), Some(ray)) = (px, ray) {
                frame.ids.push(j as u64);
                frame.pixels.push(*px);
                frame.rays.push(*ray);
            }
        }
        frame
    }

    /// Number of points seen.
    pub fn seen(&self) -> usize {
        self.ids.len()
    }

    /// True when point `id` is seen.
    pub fn sees(&self, id: u64) -> bool {
        self.ids.binary_search(&id).is_ok()
    }

    /// Keeps the points for which `keep(id)` holds; returns how many it removed.
    pub fn retain(&mut self, mut keep: impl FnMut(u64) -> bool) -> usize {
        let before = self.ids.len();
        let mut k = 0;
        for j in 0..before {
            if keep(self.ids[j]) {
                self.ids[k] = self.ids[j];
                self.pixels[k] = self.pixels[j];
                self.rays[k] = self.rays[j];
                k += 1;
            }
        }
        self.ids.truncate(k);
        self.pixels.truncate(k);
        self.rays.truncate(k);
        before - k
    }
}

/// The ray from the camera (on the robot's rotation axis at `camera_height_m`, method.md §1) to a world
/// point, in the canonical frame: X = lateral right, Y = down, Z = forward.
pub fn world_to_canonical(pose: &Pose, camera_height_m: f64, point_m: &[f64; 3]) -> Ray {
    let d = [point_m[0] - pose.x_m, point_m[1] - pose.y_m];
    let r = pose.right();
    let f = pose.forward();
    Ray::new(
        d[0] * r[0] + d[1] * r[1],
        -(point_m[2] - camera_height_m),
        d[0] * f[0] + d[1] * f[1],
    )
}

/// Renders the scene from `pose` with pixel noise of `sigma_px` on each coordinate. A point is seen
/// when its true projection is in the image and its noisy pixel still lifts.
pub fn render<R: Rng>(
    camera: &Camera,
    scene: &Scene,
    pose: &Pose,
    camera_height_m: f64,
    sigma_px: f64,
    rng: &mut R,
) -> Frame {
    let noise = Normal::new(0.0, sigma_px.max(0.0)).ok();
    let mut frame = Frame::default();
    scene.for_each_near(pose.x_m, pose.y_m, |id, p| {
        let seen = camera
            .project(&world_to_canonical(pose, camera_height_m, p))
            .and_then(|px| {
                // Draw the noise of every projected point, seen or not, so the stream of one point
                // does not depend on another's visibility.
                let n = match noise {
                    Some(n) if sigma_px > 0.0 => [n.sample(rng), n.sample(rng)],
                    _ => [0.0, 0.0],
                };
                let noisy = [px[0] + n[0], px[1] + n[1]];
                camera.lift(noisy).map(|ray| (noisy, ray))
            });
        if let Some((px, ray)) = seen {
            frame.ids.push(id);
            frame.pixels.push(px);
            frame.rays.push(ray);
        }
    });
    frame
}

/// The scene from `pose` without pixel noise (the true projections, lifted).
pub fn render_noise_free(
    camera: &Camera,
    scene: &Scene,
    pose: &Pose,
    camera_height_m: f64,
) -> Frame {
    // No noise draws no random number: any generator will do.
    let mut unused = rand_chacha::ChaCha8Rng::seed_from_u64(0);
    render(camera, scene, pose, camera_height_m, 0.0, &mut unused)
}

/// Number of scene points whose true projection from `pose` falls inside the image.
pub fn visible_count(camera: &Camera, scene: &Scene, pose: &Pose, camera_height_m: f64) -> usize {
    let mut count = 0;
    scene.for_each_near(pose.x_m, pose.y_m, |_, p| {
        if camera
            .project(&world_to_canonical(pose, camera_height_m, p))
            .is_some()
        {
            count += 1;
        }
    });
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn canonical_frame_axes() {
        // Robot at the origin heading +y: a point ahead and above is at Z > 0, Y < 0.
        let p = Pose::default();
        let r = world_to_canonical(&p, 0.0, &[1.0, 2.0, 3.0]);
        assert_eq!((r.x, r.y, r.z), (1.0, -3.0, 2.0));
        // Heading +90 deg (facing -x): the point (-2, 0) is straight ahead, (0, -1) to the right... of
        // a robot facing -x the right-hand side is +y.
        let q = Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let a = world_to_canonical(&q, 0.0, &[-2.0, 0.0, 0.0]);
        assert!((a.z - 2.0).abs() < 1e-12 && a.x.abs() < 1e-12);
        let b = world_to_canonical(&q, 0.0, &[0.0, 1.0, 0.0]);
        assert!((b.x - 1.0).abs() < 1e-12);
    }

    #[test]
    fn noise_free_render_lifts_back_to_true_rays() {
        let cam = Camera::paper_paracatadioptric_6_2();
        let scene = Scene::paper();
        let pose = Pose::new(-6.0, -4.0, 0.3);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let f = render_noise_free(&cam, &scene, &pose, 0.0);
        assert_eq!(f.seen(), 12);
        for (p, ray) in scene.points().iter().zip(&f.rays) {
            let truth = world_to_canonical(&pose, 0.0, p).normalize();
            assert!((ray - truth).norm() < 1e-9);
        }
        // With noise, the rays move by about sigma / focal.
        let g = render(&cam, &scene, &pose, 0.0, 1.0, &mut rng);
        let err: f64 = f
            .rays
            .iter()
            .zip(&g.rays)
            .map(|(a, b)| (a - b).norm())
            .sum::<f64>()
            / 12.0;
        assert!(err > 1e-4 && err < 1e-2, "{err}");
    }

    #[test]
    fn points_outside_the_field_of_view_are_not_seen() {
        let cam = Camera::paper_paracatadioptric_6_2();
        // A point 10 m ahead at 1 m height is 84 deg from the zenith: outside the 1024x768 image.
        let scene = Scene::from_points(vec![[0.0, 10.0, 1.0], [0.0, 1.0, 10.0]]).unwrap();
        let f = render_noise_free(&cam, &scene, &Pose::default(), 0.0);
        assert_eq!(f.ids, [1]);
        assert!(!f.sees(0) && f.sees(1));
        assert_eq!(visible_count(&cam, &scene, &Pose::default(), 0.0), 1);
    }
}
