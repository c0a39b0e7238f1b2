//! What happens to the light between the scene and the 8-bit image: lighting change, vignetting,
//! blur and sensor noise, each a setting, the random ones each on a seeded stream of its own.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::RenderError;

/// Seed stream of the sensor noise (per frame and row).
pub const STREAM_SENSOR_NOISE: u64 = 1;
/// Seed stream of the per-frame lighting change.
pub const STREAM_LIGHTING: u64 = 2;

/// The image effects of a render; the default is a clean image.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ImageSettings {
    /// Seed of the random effects (noise, lighting jitter).
    pub seed: u64,
    /// Standard deviation of the Gaussian sensor noise [grey levels].
    pub noise_sigma: f32,
    /// Standard deviation of the Gaussian blur [px]; 0: none.
    pub blur_sigma_px: f32,
    /// Darkening at the image corners, 0 (none) to 1 (black corners): the grey level is scaled by
    /// 1 - vignetting * r^2, r the distance from the image centre over the half diagonal.
    pub vignetting: f32,
    /// Lighting: every grey level is `gain * value + offset` (before vignetting and noise).
    pub gain: f32,
    /// Lighting offset [grey levels].
    pub offset: f32,
    /// Standard deviation of a per-frame relative change of the gain (a flickering light).
    pub gain_jitter: f32,
    /// Standard deviation of a per-frame change of the offset [grey levels].
    pub offset_jitter: f32,
}

impl Default for ImageSettings {
    fn default() -> Self {
        Self {
            seed: 1,
            noise_sigma: 0.0,
            blur_sigma_px: 0.0,
            vignetting: 0.0,
            gain: 1.0,
            offset: 0.0,
            gain_jitter: 0.0,
            offset_jitter: 0.0,
        }
    }
}

/// Seed of stream `stream` for frame `frame` (and `row`) of `seed`.
pub(super) fn stream_seed(seed: u64, stream: u64, frame: u64, row: u64) -> u64 {
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    for x in [frame, row] {
        z = (z ^ x).wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

impl ImageSettings {
    /// Checks every setting; the error names it.
    pub fn check(&self) -> Result<(), RenderError> {
        let named = [
            ("noise_sigma", self.noise_sigma),
            ("blur_sigma_px", self.blur_sigma_px),
            ("gain_jitter", self.gain_jitter),
            ("offset_jitter", self.offset_jitter),
            ("gain", self.gain),
        ];
        for (field, v) in named {
            if !(v.is_finite() && v >= 0.0) {
                return Err(RenderError::setting(field, format!("= {v} must be >= 0")));
            }
        }
        if self.blur_sigma_px > 10.0 {
            return Err(RenderError::setting(
                "blur_sigma_px",
                format!("= {} must be <= 10", self.blur_sigma_px),
            ));
        }
        if !(0.0..=1.0).contains(&self.vignetting) {
            return Err(RenderError::setting(
                "vignetting",
                format!("= {} must be in [0, 1]", self.vignetting),
            ));
        }
        if !self.offset.is_finite() {
            return Err(RenderError::setting("offset", "is not finite"));
        }
        Ok(())
    }

    /// The lighting (gain, offset) of frame `frame`: the fixed values with this frame's jitter.
    pub fn lighting(&self, frame: u64) -> (f32, f32) {
        if self.gain_jitter == 0.0 && self.offset_jitter == 0.0 {
            return (self.gain, self.offset);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(stream_seed(self.seed, STREAM_LIGHTING, frame, 0));
        let g: f32 = rng.sample(StandardNormal);
        let o: f32 = rng.sample(StandardNormal);
        (
            (self.gain * (1.0 + self.gain_jitter * g)).max(0.0),
            self.offset + self.offset_jitter * o,
        )
    }
}

/// Separable Gaussian blur of a `width` x `height` image in place (edges clamped).
pub(super) fn blur(image: &mut [f32], width: usize, height: usize, sigma_px: f32) {
    if sigma_px <= 0.0 || width == 0 || height == 0 {
        return;
    }
    let radius = (3.0 * sigma_px).ceil() as usize;
    let kernel: Vec<f32> = (0..=2 * radius)
        .map(|k| {
            let x = k as f32 - radius as f32;
            (-0.5 * x * x / (sigma_px * sigma_px)).exp()
        })
        .collect();
    let sum: f32 = kernel.iter().sum();
    let kernel: Vec<f32> = kernel.iter().map(|k| k / sum).collect();
    let r = radius as isize;
    let mut tmp = vec![0.0f32; image.len()];
    tmp.par_chunks_mut(width)
        .zip(image.par_chunks(width))
        .for_each(|(out, row)| {
            for (x, o) in out.iter_mut().enumerate() {
                *o = kernel
                    .iter()
                    .enumerate()
                    .map(|(k, w)| {
                        let xi = (x as isize + k as isize - r).clamp(0, width as isize - 1);
                        w * row[xi as usize]
                    })
                    .sum();
            }
        });
    let tmp_ref = &tmp;
    image
        .par_chunks_mut(width)
        .enumerate()
        .for_each(|(y, out)| {
            for (k, w) in kernel.iter().enumerate() {
                let yi = (y as isize + k as isize - r).clamp(0, height as isize - 1) as usize;
                let src = &tmp_ref[yi * width..(yi + 1) * width];
                if k == 0 {
                    out.iter_mut().zip(src).for_each(|(o, s)| *o = w * s);
                } else {
                    out.iter_mut().zip(src).for_each(|(o, s)| *o += w * s);
                }
            }
        });
}

/// `v` rounded to the nearest grey level in 0 to 255 (halves up), without a library call.
#[inline]
fn to_u8(v: f32) -> u8 {
    (v.clamp(0.0, 255.0) + 0.5) as u8
}

/// Adds sensor noise of `sigma` grey levels to row `row` of frame `frame`, then rounds to 8 bits.
pub(super) fn quantise_row(
    values: &[f32],
    out: &mut [u8],
    settings: &ImageSettings,
    frame: u64,
    row: u64,
) {
    if settings.noise_sigma > 0.0 {
        let mut rng =
            ChaCha8Rng::seed_from_u64(stream_seed(settings.seed, STREAM_SENSOR_NOISE, frame, row));
        for (o, v) in out.iter_mut().zip(values) {
            let n: f32 = rng.sample(StandardNormal);
            *o = to_u8(v + settings.noise_sigma * n);
        }
    } else {
        for (o, v) in out.iter_mut().zip(values) {
            *o = to_u8(*v);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blur_keeps_a_flat_image_and_spreads_an_impulse() {
        let mut flat = vec![100.0f32; 20 * 10];
        blur(&mut flat, 20, 10, 1.5);
        assert!(flat.iter().all(|v| (v - 100.0).abs() < 1e-3));
        let mut dot = vec![0.0f32; 21 * 21];
        dot[10 * 21 + 10] = 1000.0;
        blur(&mut dot, 21, 21, 1.0);
        let total: f32 = dot.iter().sum();
        assert!((total - 1000.0).abs() < 0.5, "{total}");
        assert!(dot[10 * 21 + 10] < 200.0 && dot[10 * 21 + 11] > 50.0);
    }

    #[test]
    fn settings_are_checked_by_name() {
        let bad = ImageSettings {
            vignetting: 1.5,
            ..ImageSettings::default()
        };
        assert_eq!(bad.check().unwrap_err().field(), "vignetting");
        let bad = ImageSettings {
            noise_sigma: -1.0,
            ..ImageSettings::default()
        };
        assert_eq!(bad.check().unwrap_err().field(), "noise_sigma");
        assert!(ImageSettings::default().check().is_ok());
    }

    #[test]
    fn lighting_jitter_is_seeded_per_frame() {
        let s = ImageSettings {
            gain_jitter: 0.1,
            ..ImageSettings::default()
        };
        assert_eq!(s.lighting(3), s.lighting(3));
        assert_ne!(s.lighting(3), s.lighting(4));
        assert_eq!(ImageSettings::default().lighting(9), (1.0, 0.0));
    }
}
