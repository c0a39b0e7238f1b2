//! Renderer tests: determinism, consistency of rendered pixels with [`Camera::project`] for every
//! kind of camera, and the effect of each image setting.

use super::*;
use crate::camera::{Camera, CameraIntrinsics};
use nalgebra::Vector3;

/// A 640x480 camera of each kind: perspective and fisheye looking forward, the catadioptric ones up.
pub(crate) fn cameras() -> Vec<(&'static str, Camera)> {
    let k = |f: f64, xi: f64| CameraIntrinsics::new(f, f, 319.5, 239.5, xi);
    vec![
        (
            "perspective",
            Camera::perspective_forward(k(500.0, 0.0), 640, 480).unwrap(),
        ),
        (
            "paracatadioptric",
            Camera::paracatadioptric_up(k(300.0, 1.0), 640, 480).unwrap(),
        ),
        (
            "hypercatadioptric",
            Camera::hypercatadioptric_up(k(290.0, 0.9662), 640, 480).unwrap(),
        ),
        (
            "fisheye",
            Camera::fisheye_forward(k(374.0, 1.6), 640, 480).unwrap(),
        ),
    ]
}

/// A room of 6 x 8 m, 3 m high, with two boxes; coarse rectangles only (large flat areas).
pub(super) fn room() -> TexturedScene {
    let texture = Texture {
        levels: 2,
        scale_m: 0.8,
        ..Texture::default()
    };
    let boxes = [
        BoxSpec {
            centre_m: [1.5, 2.0],
            size_m: [0.6, 0.8, 1.0],
            yaw_rad: 0.3,
        },
        BoxSpec {
            centre_m: [-1.0, -2.0],
            size_m: [1.0, 0.5, 0.7],
            yaw_rad: 0.0,
        },
    ];
    TexturedScene::room(&[[-1.0, -2.0], [1.0, 2.0]], 2.0, 3.0, &boxes, texture)
}

pub(super) fn pose() -> CameraPose {
    CameraPose::planar(0.2, -0.5, 0.4, 1.0)
}

#[test]
fn the_same_seed_and_frame_give_the_same_image() {
    let (_, camera) = &cameras()[0];
    let r = Renderer::new(camera);
    let settings = ImageSettings {
        noise_sigma: 3.0,
        gain_jitter: 0.05,
        ..ImageSettings::default()
    };
    let a = r.render(&room(), &pose(), &settings, 7);
    let b = r.render(&room(), &pose(), &settings, 7);
    assert_eq!(a, b);
    assert_eq!((a.width(), a.height()), (640, 480));
    // Another frame index draws other noise; without noise the frame index changes nothing.
    let c = r.render(&room(), &pose(), &settings, 8);
    assert_ne!(a, c);
    let clean = ImageSettings::default();
    assert_eq!(
        r.render(&room(), &pose(), &clean, 1),
        r.render(&room(), &pose(), &clean, 2)
    );
    // Another seed, other noise.
    let other = ImageSettings {
        seed: 2,
        ..settings
    };
    assert_ne!(a, r.render(&room(), &pose(), &other, 7));
}

#[test]
fn a_plane_point_renders_with_its_texture_value_at_its_projected_pixel() {
    let scene = room();
    let pose = pose();
    for (name, camera) in cameras() {
        let r = Renderer::new(&camera);
        let image = r.render(&scene, &pose, &ImageSettings::default(), 0);
        let (mut checked, mut agree, mut seen_rects) = (0, 0, std::collections::BTreeSet::new());
        for (k, rect) in scene.rects.iter().enumerate() {
            for i in 1..40 {
                for j in 1..40 {
                    let (a, b) = (
                        rect.size_m[0] * i as f64 / 40.0,
                        rect.size_m[1] * j as f64 / 40.0,
                    );
                    let p = rect.point_at(a, b);
                    let ray = pose.canonical_ray_to(&p);
                    let Some(px) = camera.project(&ray) else {
                        continue;
                    };
                    // The point must be what the camera sees there (not hidden by a box).
                    let Some(hit) = trace(&scene, &pose, &ray) else {
                        continue;
                    };
                    if hit.rect != k {
                        continue;
                    }
                    // Only where the texture is flat over a few centimetres around the point
                    // (the rounding to the pixel grid moves the sample by up to half a pixel).
                    let v = rect.value_at(a, b);
                    let flat = [(-1.0, 0.0), (1.0, 0.0), (0.0, -1.0), (0.0, 1.0)]
                        .iter()
                        .all(|(da, db)| {
                            (rect.value_at(a + 0.015 * da, b + 0.015 * db) - v).abs() < 1.5
                        });
                    let (x, y) = (px[0].round(), px[1].round());
                    if !flat || !camera.in_image([x, y]) {
                        continue;
                    }
                    // Only where the pixel's footprint is small enough for the texture to be drawn
                    // in full (coarser footprints fade its detail by design).
                    let side = |dx: f64, dy: f64| camera.intrinsics().lift([x + dx, y + dy]);
                    let Some((l, r)) = side(-0.5, 0.0).zip(side(0.5, 0.0)) else {
                        continue;
                    };
                    let Some((t, b2)) = side(0.0, -0.5).zip(side(0.0, 0.5)) else {
                        continue;
                    };
                    let spread = l.angle(&r).max(t.angle(&b2));
                    let cos = (rect.normal().dot(&ray) / ray.norm()).abs().max(0.15);
                    if hit.distance_m * spread / cos > 0.02 {
                        continue;
                    }
                    checked += 1;
                    seen_rects.insert(k);
                    let rendered = f32::from(image.get_pixel(x as u32, y as u32)[0]);
                    if (rendered - v).abs() <= 2.5 {
                        agree += 1;
                    }
                }
            }
        }
        assert!(checked >= 60, "{name}: only {checked} points checked");
        assert!(seen_rects.len() >= 2, "{name}: {seen_rects:?}");
        // Nearly all: a few land within a pixel of a box's silhouette.
        assert!(
            agree * 100 >= checked * 97,
            "{name}: {agree} of {checked} agree"
        );
    }
}

#[test]
fn every_camera_kind_sees_texture_and_fills_its_image() {
    for (name, camera) in cameras() {
        let image = Renderer::new(&camera).render(&room(), &pose(), &ImageSettings::default(), 0);
        let mut histogram = [0usize; 256];
        image.pixels().for_each(|p| histogram[p[0] as usize] += 1);
        let distinct = histogram.iter().filter(|&&n| n > 50).count();
        assert!(distinct > 40, "{name}: {distinct} grey levels");
    }
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    s / n.max(1) as f64
}

#[test]
fn lighting_vignetting_blur_and_noise_change_what_they_should() {
    let (_, camera) = &cameras()[0];
    let r = Renderer::new(camera);
    let (scene, pose) = (room(), pose());
    let clean = r.render(&scene, &pose, &ImageSettings::default(), 0);
    let with = |s: ImageSettings| r.render(&scene, &pose, &s, 0);
    let base = ImageSettings::default();
    let grey = |img: &GrayImage| mean(img.pixels().map(|p| f64::from(p[0])));
    // Gain halves every grey level; an offset adds to it (away from saturation).
    let half = with(ImageSettings { gain: 0.5, ..base });
    let ratio = grey(&half) / grey(&clean);
    assert!((ratio - 0.5).abs() < 0.01, "{ratio}");
    let brighter = with(ImageSettings {
        offset: 20.0,
        ..base
    });
    let lifted = grey(&brighter) - grey(&clean);
    assert!(lifted > 17.0 && lifted <= 20.5, "{lifted}");
    // Vignetting darkens the corners, not the centre.
    let vignetted = with(ImageSettings {
        vignetting: 0.6,
        ..base
    });
    let at = |img: &GrayImage, x: u32, y: u32| f64::from(img.get_pixel(x, y)[0]);
    assert_eq!(at(&vignetted, 320, 240), at(&clean, 320, 240));
    let corner = |img: &GrayImage| {
        mean(
            (0..20)
                .flat_map(|x| (0..20).map(move |y| (x, y)))
                .map(|(x, y)| at(img, x, y)),
        )
    };
    assert!(corner(&vignetted) < 0.5 * corner(&clean) + 1.0);
    // Blur lowers the gradient energy (mean squared difference of neighbours), keeps the mean.
    let gradient = |img: &GrayImage| {
        mean(
            (1..640)
                .flat_map(|x| (0..480).map(move |y| (x, y)))
                .map(|(x, y)| (at(img, x, y) - at(img, x - 1, y)).powi(2)),
        )
    };
    let blurred = with(ImageSettings {
        blur_sigma_px: 1.5,
        ..base
    });
    let (gb, gc) = (gradient(&blurred), gradient(&clean));
    assert!(gb < 0.7 * gc, "{gb} {gc}");
    assert!((grey(&blurred) - grey(&clean)).abs() < 1.0);
    // Noise of sigma 4: the difference from the clean image has that spread and no bias.
    let noisy = with(ImageSettings {
        noise_sigma: 4.0,
        ..base
    });
    let diffs: Vec<f64> = noisy
        .pixels()
        .zip(clean.pixels())
        .map(|(a, b)| f64::from(a[0]) - f64::from(b[0]))
        .collect();
    let bias = mean(diffs.iter().copied());
    let sd = mean(diffs.iter().map(|d| (d - bias) * (d - bias))).sqrt();
    assert!(bias.abs() < 0.1 && (sd - 4.0).abs() < 0.3, "{bias} {sd}");
    // A lighting jitter changes the brightness from frame to frame, nothing else.
    let flicker = ImageSettings {
        gain_jitter: 0.2,
        ..base
    };
    let g1 = grey(&r.render(&scene, &pose, &flicker, 1));
    let g2 = grey(&r.render(&scene, &pose, &flicker, 2));
    assert!((g1 - g2).abs() > 0.5, "{g1} {g2}");
}

#[test]
fn pixels_outside_the_model_are_black_and_rays_lift() {
    // A fisheye of a narrow xi range: the image corners lie outside its model.
    let camera = Camera::fisheye_forward(
        CameraIntrinsics::new(150.0, 150.0, 319.5, 239.5, 1.2),
        640,
        480,
    )
    .unwrap();
    let r = Renderer::new(&camera);
    assert!(r.ray(0, 0).is_none());
    assert!(r.ray(640, 0).is_none());
    let centre = r.ray(320, 240).unwrap();
    assert!((centre.norm() - 1.0).abs() < 1e-6 && centre.z > 0.99);
    let image = r.render(&room(), &pose(), &ImageSettings::default(), 0);
    assert_eq!(image.get_pixel(0, 0)[0], 0);
    assert!(image.get_pixel(320, 240)[0] > 0);
}

#[test]
fn the_world_builders_place_their_surfaces() {
    let route: Vec<[f64; 2]> = (0..=40).map(|i| [0.0, f64::from(i) * 0.1]).collect();
    let t = Texture::default();
    // Walls 1 m either side of a straight 4 m route, 2 m high, panels of about 0.5 m.
    let walls = TexturedScene::walls_along(&route, 1.0, 2.0, 0.5, t);
    let vertical: Vec<_> = walls
        .rects
        .iter()
        .filter(|r| r.normal().z.abs() < 1e-9)
        .collect();
    let sides: Vec<_> = vertical
        .iter()
        .filter(|r| (r.corner_m.x.abs() - 1.0).abs() < 1e-9 && r.u_axis.y.abs() > 0.99)
        .collect();
    assert_eq!(sides.len(), 16, "{}", sides.len());
    assert!(sides
        .iter()
        .all(|r| (r.size_m[1] - 2.0).abs() < 1e-9 && (r.size_m[0] - 0.5).abs() < 1e-6));
    // The end walls across the route, 1 m beyond its ends; one floor at z = 0.
    assert!(vertical.iter().any(|r| (r.corner_m.y - 5.0).abs() < 1e-9));
    assert!(vertical.iter().any(|r| (r.corner_m.y + 1.0).abs() < 1e-9));
    let floors: Vec<_> = walls
        .rects
        .iter()
        .filter(|r| r.normal().z.abs() > 0.99)
        .collect();
    assert_eq!(floors.len(), 1);
    assert_eq!(floors[0].corner_m.z, 0.0);
    // Panels have their own patterns.
    assert_ne!(sides[0].texture.seed, sides[1].texture.seed);
    // A ceiling over the route and its margin.
    let ceiling = TexturedScene::ceiling(&route, 3.0, 2.0, t);
    let c = &ceiling.rects[0];
    assert_eq!(
        (c.corner_m.x, c.corner_m.y, c.corner_m.z),
        (-2.0, -2.0, 3.0)
    );
    assert!((c.size_m[0] - 4.0).abs() < 1e-9 && (c.size_m[1] - 8.0).abs() < 1e-9);
    // A box: four sides and a top; the camera above the route sees the ceiling straight up.
    let mut with_box = TexturedScene::new();
    with_box.add_box(
        &BoxSpec {
            centre_m: [0.0, 0.0],
            size_m: [1.0, 2.0, 0.5],
            yaw_rad: 0.0,
        },
        t,
    );
    assert_eq!(with_box.rects.len(), 5);
    let up = CameraPose::planar(0.0, 1.0, 0.0, 1.0);
    let hit = trace(&ceiling, &up, &Vector3::new(0.0, -1.0, 0.0)).unwrap();
    assert!(
        (hit.distance_m - 2.0).abs() < 1e-12
            && (hit.point_m - Vector3::new(0.0, 1.0, 3.0)).norm() < 1e-12
    );
}
