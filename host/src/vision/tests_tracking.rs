//! Tracking accuracy against images of known motion: the renderer's procedural texture drawn
//! twice, the second time through a known warp, so the true position of every corner in the
//! second image is known exactly.

use super::corners::{detect_corners, CornerOptions};
use super::lk::{track, LkOptions};
use super::pyramid::{Pyramid, DEFAULT_LEVELS};
use super::render::Texture;
use image::GrayImage;

const W: u32 = 640;
const H: u32 = 480;
/// Texture units per pixel of the drawn images [m/px].
const M_PER_PX: f32 = 1e-3;

/// A `width` x `height` image whose pixel (x, y) shows the point `warp(x, y)` [px] of the
/// renderer's texture seeded `seed` (4 levels of rectangles, cells from 60 px down to about 6 px),
/// each pixel band-limited to its own footprint as the renderer does; grey level
/// `gain * value + offset`.
pub(super) fn draw(
    seed: u64,
    width: u32,
    height: u32,
    gain: f64,
    offset: f64,
    warp: impl Fn(f64, f64) -> (f64, f64),
) -> GrayImage {
    let texture = Texture {
        seed,
        scale_m: 60.0 * M_PER_PX,
        levels: 4,
        ..Texture::default()
    };
    GrayImage::from_fn(width, height, |x, y| {
        let (u, v) = warp(f64::from(x), f64::from(y));
        let value = texture.sample(u as f32 * M_PER_PX, v as f32 * M_PER_PX, M_PER_PX);
        image::Luma([(gain * f64::from(value) + offset).round().clamp(0.0, 255.0) as u8])
    })
}

/// A motion of the image: `inverse` maps a pixel of the second image to the texture point it
/// shows, `forward` maps a pixel of the first image (identity warp) to where it appears.
struct Motion {
    name: &'static str,
    inverse: Box<dyn Fn(f64, f64) -> (f64, f64)>,
    forward: Box<dyn Fn([f64; 2]) -> [f64; 2]>,
    gain: f64,
    offset: f64,
}

fn shift(name: &'static str, dx: f64, dy: f64) -> Motion {
    Motion {
        name,
        inverse: Box::new(move |u, v| (u - dx, v - dy)),
        forward: Box::new(move |p| [p[0] + dx, p[1] + dy]),
        gain: 1.0,
        offset: 0.0,
    }
}

fn rotation(name: &'static str, deg: f64, dx: f64, dy: f64) -> Motion {
    let (s, c) = deg.to_radians().sin_cos();
    let (cx, cy) = (f64::from(W) / 2.0, f64::from(H) / 2.0);
    Motion {
        name,
        inverse: Box::new(move |u, v| {
            let (x, y) = (u - dx - cx, v - dy - cy);
            (c * x + s * y + cx, -s * x + c * y + cy)
        }),
        forward: Box::new(move |p| {
            let (x, y) = (p[0] - cx, p[1] - cy);
            [c * x - s * y + cx + dx, s * x + c * y + cy + dy]
        }),
        gain: 1.0,
        offset: 0.0,
    }
}

/// Tracking statistics of one pair: tracked fraction, median and maximum error [px].
struct Stats {
    tracked: f64,
    median_px: f64,
    p95_px: f64,
    max_px: f64,
    /// Fraction of the tracked points more than 1 px off (left to RANSAC).
    outliers: f64,
}

fn evaluate(motion: &Motion, seed: u64) -> Stats {
    let a = draw(seed, W, H, 1.0, 0.0, |u, v| (u, v));
    let b = draw(seed, W, H, motion.gain, motion.offset, &motion.inverse);
    let corners = detect_corners(&a, &CornerOptions::default(), &[]);
    assert!(corners.len() >= 150, "{} corners", corners.len());
    let (pa, pb) = (
        Pyramid::build(&a, DEFAULT_LEVELS),
        Pyramid::build(&b, DEFAULT_LEVELS),
    );
    let got = track(&pa, &pb, &corners, None, &LkOptions::default()).unwrap();
    let mut errors: Vec<f64> = Vec::new();
    let mut expected_inside = 0usize;
    for (p, q) in corners.iter().zip(&got) {
        let truth = (motion.forward)(*p);
        // Only points whose window stays inside the second image can be tracked.
        let inside = truth[0] > 12.0
            && truth[1] > 12.0
            && truth[0] < f64::from(W) - 12.0
            && truth[1] < f64::from(H) - 12.0;
        if !inside {
            continue;
        }
        expected_inside += 1;
        if let Some(q) = q {
            errors.push((q[0] - truth[0]).hypot(q[1] - truth[1]));
        }
    }
    errors.sort_by(f64::total_cmp);
    let at = |f: f64| errors[((errors.len() - 1) as f64 * f).round() as usize];
    let s = Stats {
        tracked: errors.len() as f64 / expected_inside as f64,
        median_px: at(0.5),
        p95_px: at(0.95),
        max_px: at(1.0),
        outliers: errors.iter().filter(|e| **e > 1.0).count() as f64 / errors.len() as f64,
    };
    eprintln!(
        "{:<10} tracked {:5.1}% of {expected_inside}, error median {:.4} px, p95 {:.4}, max {:.3}, outliers {:.1}%",
        motion.name,
        100.0 * s.tracked,
        s.median_px,
        s.p95_px,
        s.max_px,
        100.0 * s.outliers
    );
    s
}

#[test]
fn sub_pixel_shifts_are_tracked_to_a_few_hundredths_of_a_pixel() {
    for (i, (dx, dy)) in [(0.25, 0.0), (3.37, -1.81), (-12.6, 7.45), (15.3, -9.8)]
        .into_iter()
        .enumerate()
    {
        // Measured: tracked 100, 100, 88, 83%, median 0.020-0.031 px, p95 below 0.06 px.
        let s = evaluate(&shift("shift", dx, dy), 10 + i as u64);
        assert!(s.tracked > 0.8, "{dx},{dy}: {}", s.tracked);
        assert!(s.median_px < 0.04, "{dx},{dy}: {}", s.median_px);
        assert!(s.p95_px < 0.1, "{dx},{dy}: {}", s.p95_px);
        assert!(s.outliers < 0.02, "{dx},{dy}: {}", s.outliers);
    }
}

#[test]
fn small_rotations_are_tracked_to_a_few_tenths_of_a_pixel() {
    for (i, deg) in [2.0, -5.0].into_iter().enumerate() {
        // Measured: tracked 91 and 75%, median 0.07 and 0.19 px, p95 0.15 and 0.39 px.
        let s = evaluate(&rotation("rotation", deg, 2.5, -1.5), 20 + i as u64);
        assert!(s.tracked > 0.7, "{deg}: {}", s.tracked);
        assert!(s.median_px < 0.4, "{deg}: {}", s.median_px);
        assert!(s.p95_px < 0.6, "{deg}: {}", s.p95_px);
        assert!(s.outliers < 0.03, "{deg}: {}", s.outliers);
    }
}

#[test]
fn a_lighting_change_keeps_most_tracks_within_a_tenth_of_a_pixel() {
    for (i, (gain, offset)) in [(0.8, 20.0), (1.15, 0.0), (0.6, 60.0)]
        .into_iter()
        .enumerate()
    {
        let mut m = shift("lighting", 4.6, 2.2);
        m.gain = gain;
        m.offset = offset;
        let s = evaluate(&m, 30 + i as u64);
        assert!(s.tracked > 0.8, "{gain}: {}", s.tracked);
        assert!(s.median_px < 0.1, "{gain}: {}", s.median_px);
    }
}

#[test]
fn a_wrong_motion_is_caught_by_the_forward_backward_check() {
    // Tracking into an unrelated image: whatever converges must not round-trip consistently
    // for most points.
    let a = draw(40, W, H, 1.0, 0.0, |u, v| (u, v));
    let b = draw(41, W, H, 1.0, 0.0, |u, v| (u, v));
    let corners = detect_corners(&a, &CornerOptions::default(), &[]);
    let got = track(
        &Pyramid::build(&a, DEFAULT_LEVELS),
        &Pyramid::build(&b, DEFAULT_LEVELS),
        &corners,
        None,
        &LkOptions::default(),
    )
    .unwrap();
    let kept = got.iter().filter(|q| q.is_some()).count();
    eprintln!("unrelated images: {kept} of {} kept", corners.len());
    assert!(kept * 10 < corners.len(), "{kept} of {}", corners.len());
}

#[test]
fn different_sizes_and_bad_predictions_are_errors() {
    let a = Pyramid::build(&image::GrayImage::new(64, 48), 3);
    let b = Pyramid::build(&image::GrayImage::new(64, 40), 3);
    assert!(track(&a, &b, &[[10.0, 10.0]], None, &LkOptions::default()).is_err());
    assert!(track(&a, &a, &[[10.0, 10.0]], Some(&[]), &LkOptions::default()).is_err());
    assert_eq!(
        track(&a, &a, &[], None, &LkOptions::default()),
        Ok(Vec::new())
    );
}
