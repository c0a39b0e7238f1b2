//! The renderer's images stay those it drew before its speed-ups: frames of each camera kind in
//! the benchmark worlds (and the boxes' room) are compared, by a 64-bit hash of their pixels,
//! with those the previous renderer drew of the same poses and settings (the speed-ups change
//! no pixel).

use super::bench_worlds::bench_worlds;
use super::tests::{cameras, pose, room};
use super::*;

/// FNV-1a over the image's pixels.
fn fnv1a(image: &GrayImage) -> u64 {
    image.as_raw().iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Hashes of frames 0, 5 and 11 in each benchmark world, clean and with the pixels scenarios'
/// sensor noise (sigma 1), then of each camera in the boxes' room with blur, vignetting and a
/// lighting change.
fn hashes() -> Vec<(String, u64)> {
    let noisy = ImageSettings {
        noise_sigma: 1.0,
        ..ImageSettings::default()
    };
    let mut out = Vec::new();
    for world in bench_worlds().unwrap() {
        let r = Renderer::new(&world.camera);
        for i in [0, 5, 11] {
            for (label, settings) in [("clean", ImageSettings::default()), ("noisy", noisy)] {
                let image = r.render(&world.scene, &world.pose(i), &settings, i as u64);
                out.push((format!("{} {i} {label}", world.name), fnv1a(&image)));
            }
        }
    }
    let effects = ImageSettings {
        noise_sigma: 2.0,
        blur_sigma_px: 0.8,
        vignetting: 0.3,
        gain_jitter: 0.05,
        ..ImageSettings::default()
    };
    for (name, camera) in cameras() {
        let image = Renderer::new(&camera).render(&room(), &pose(), &effects, 3);
        out.push((format!("{name} room effects"), fnv1a(&image)));
    }
    out
}

/// The previous renderer's hashes of [`hashes`]' frames (the first, the clean frame 0 of the walls,
/// was recorded with the exact culling of the tiles; its noisy twin before it).
const PREVIOUS: [(&str, u64); 28] = [
    ("perspective (walls) 0 clean", 0xc9c3e524a6c2dc49),
    ("perspective (walls) 0 noisy", 0x332dc7ce13aedf66),
    ("perspective (walls) 5 clean", 0x5e7a91b168b339d8),
    ("perspective (walls) 5 noisy", 0x0fa68bb5dfe5102d),
    ("perspective (walls) 11 clean", 0x12a678acfffbd11c),
    ("perspective (walls) 11 noisy", 0x106c59cf2512c93f),
    ("paracatadioptric (ceiling) 0 clean", 0xe4b00385dcd9ce49),
    ("paracatadioptric (ceiling) 0 noisy", 0x30be6c66b8222b5b),
    ("paracatadioptric (ceiling) 5 clean", 0xe9e0406422ec3c14),
    ("paracatadioptric (ceiling) 5 noisy", 0x8713d16d653e5fae),
    ("paracatadioptric (ceiling) 11 clean", 0x41fa7eb2674db00b),
    ("paracatadioptric (ceiling) 11 noisy", 0xb79ab467f772eb68),
    ("hypercatadioptric (ceiling) 0 clean", 0x9d7de445f171a2fb),
    ("hypercatadioptric (ceiling) 0 noisy", 0x4cc6252a168d4a54),
    ("hypercatadioptric (ceiling) 5 clean", 0xa56175c0c6efb721),
    ("hypercatadioptric (ceiling) 5 noisy", 0xc40558c0fcd4e69a),
    ("hypercatadioptric (ceiling) 11 clean", 0x12a22f012c133ee2),
    ("hypercatadioptric (ceiling) 11 noisy", 0xc9b178da227524dc),
    ("fisheye (room) 0 clean", 0x7599e03792b1907a),
    ("fisheye (room) 0 noisy", 0x43cb7f28169b09b8),
    ("fisheye (room) 5 clean", 0x92e90f7b8a514702),
    ("fisheye (room) 5 noisy", 0x732f9e7613e8c6b2),
    ("fisheye (room) 11 clean", 0x10c637a54dd0217d),
    ("fisheye (room) 11 noisy", 0x025fb7febce32721),
    ("perspective room effects", 0x621b9219084d34e3),
    ("paracatadioptric room effects", 0x3719da79d7d44868),
    ("hypercatadioptric room effects", 0xca33c516bb78c8cc),
    ("fisheye room effects", 0xfdfb3990bb713aa6),
];

#[test]
fn frames_are_those_the_previous_renderer_drew() {
    let got = hashes();
    assert_eq!(got.len(), PREVIOUS.len());
    let differ: Vec<&str> = got
        .iter()
        .zip(PREVIOUS)
        .filter(|((name, h), (previous_name, previous))| {
            assert_eq!(name, previous_name);
            h != previous
        })
        .map(|((name, _), _)| name.as_str())
        .collect();
    assert!(differ.is_empty(), "frames that changed: {differ:?}");
}
