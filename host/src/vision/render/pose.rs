//! Where a camera is in the world: its centre and the rotation of its canonical frame (X lateral
//! right, Y down, Z forward; method.md §1) into the world frame (x, y horizontal, z up).

use nalgebra::{Matrix3, Vector3};

/// A camera's pose in the world: canonical-frame directions rotated into the world, and its centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraPose {
    /// World direction = `world_from_canonical` * canonical direction.
    pub world_from_canonical: Matrix3<f64>,
    /// The camera centre in the world [m].
    pub centre_m: Vector3<f64>,
}

impl CameraPose {
    /// The camera of a robot at planar pose (x, y, phi) (method.md §1: at phi = 0 the robot drives
    /// along +y, its right is +x), on the rotation axis at `height_m` above the ground.
    pub fn planar(x_m: f64, y_m: f64, phi_rad: f64, height_m: f64) -> Self {
        let (s, c) = phi_rad.sin_cos();
        // Columns: canonical X = right (cos, sin, 0), Y = down, Z = forward (-sin, cos, 0).
        let world_from_canonical = Matrix3::new(c, 0.0, -s, s, 0.0, c, 0.0, -1.0, 0.0);
        Self {
            world_from_canonical,
            centre_m: Vector3::new(x_m, y_m, height_m),
        }
    }

    /// The canonical-frame ray (not normalised) from the camera to the world point `point_m`.
    pub fn canonical_ray_to(&self, point_m: &Vector3<f64>) -> Vector3<f64> {
        self.world_from_canonical.transpose() * (point_m - self.centre_m)
    }

    /// The world direction of a canonical-frame ray.
    pub fn world_direction(&self, ray_canonical: &Vector3<f64>) -> Vector3<f64> {
        self.world_from_canonical * ray_canonical
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_pose_follows_the_canonical_axes() {
        // Heading +y at the origin, camera 1 m up: a point ahead and above is at Z > 0, Y < 0.
        let p = CameraPose::planar(0.0, 0.0, 0.0, 1.0);
        let r = p.canonical_ray_to(&Vector3::new(1.0, 2.0, 4.0));
        assert!((r - Vector3::new(1.0, -3.0, 2.0)).norm() < 1e-12);
        // Facing -x (phi = +90 deg): (-2, 0) is straight ahead, +y is to the right.
        let q = CameraPose::planar(0.0, 0.0, std::f64::consts::FRAC_PI_2, 0.0);
        let a = q.canonical_ray_to(&Vector3::new(-2.0, 0.0, 0.0));
        assert!((a - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
        let b = q.canonical_ray_to(&Vector3::new(0.0, 1.0, 0.0));
        assert!((b - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        assert!((q.world_direction(&a) - Vector3::new(-2.0, 0.0, 0.0)).norm() < 1e-12);
    }
}
