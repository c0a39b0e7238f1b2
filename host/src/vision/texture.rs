//! A procedural, corner-rich texture for test and benchmark images: several octaves of random
//! grey cells with soft (about one pixel wide) edges, so a warp by a sub-pixel motion changes the
//! image smoothly and the true motion of every pixel is known exactly.
//!
//! Not a checkerboard: cell values are random at each octave, and the octaves' grids are offset
//! against each other, so corners of every contrast and shape appear.

use image::GrayImage;

/// A seeded procedural texture on the plane, in texture units (one unit = one pixel of an
/// image drawn with the identity warp).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Texture {
    seed: u64,
    /// Side of the coarsest cells [texture units].
    cell_size: f64,
}

/// Octaves of the texture: each halves the cell size and the weight.
const OCTAVES: usize = 3;

/// Half-width of a cell edge's soft transition [texture units].
const EDGE_HALF_WIDTH: f64 = 0.75;

fn hash(seed: u64, ix: i64, iy: i64, octave: usize) -> u64 {
    // splitmix64's finaliser over a key that mixes each coordinate with its own odd constant.
    let mut h = seed
        ^ (ix as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (octave as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h = (h ^ (h >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h = (h ^ (h >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^ (h >> 31)
}

/// A cell's grey value in [0, 1].
fn cell_value(seed: u64, ix: i64, iy: i64, octave: usize) -> f64 {
    (hash(seed, ix, iy, octave) >> 11) as f64 / (1u64 << 53) as f64
}

/// Weight of the cell at the right/bottom of an edge: 0 well left of it, 1 well right (smoothstep).
fn edge_weight(frac: f64, cell: f64) -> f64 {
    // Distance (texture units) past the nearest edge, signed: frac near 0 is just past an edge.
    let d = if frac < 0.5 {
        frac * cell
    } else {
        (frac - 1.0) * cell
    };
    let t = ((d / EDGE_HALF_WIDTH + 1.0) / 2.0).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

impl Texture {
    /// A texture with coarsest cells of `cell_size` texture units (at least 4).
    pub fn new(seed: u64, cell_size: f64) -> Texture {
        Texture {
            seed,
            cell_size: cell_size.max(4.0),
        }
    }

    /// Intensity in [0, 1] at texture point (x, y).
    pub fn value(&self, x: f64, y: f64) -> f64 {
        let mut sum = 0.0;
        let mut weight = 0.0;
        let mut cell = self.cell_size;
        let mut w = 1.0;
        for octave in 0..OCTAVES {
            // Offset the octave's grid so edges of different octaves do not coincide.
            let off = 0.37 * cell * (octave as f64 + 1.0);
            let (u, v) = ((x + off) / cell, (y + off * 1.7) / cell);
            let (fu, fv) = (u.floor(), v.floor());
            let (ix, iy) = (fu as i64, fv as i64);
            let (du, dv) = (u - fu, v - fv);
            // The soft edge blends the cell with its neighbour on the near side.
            let (nx, wx) = if du < 0.5 {
                (ix - 1, 1.0 - edge_weight(du, cell))
            } else {
                (ix + 1, edge_weight(du, cell))
            };
            let (ny, wy) = if dv < 0.5 {
                (iy - 1, 1.0 - edge_weight(dv, cell))
            } else {
                (iy + 1, edge_weight(dv, cell))
            };
            let c = |a, b| cell_value(self.seed, a, b, octave);
            let top = c(ix, iy) * (1.0 - wx) + c(nx, iy) * wx;
            let bottom = c(ix, ny) * (1.0 - wx) + c(nx, ny) * wx;
            sum += w * (top * (1.0 - wy) + bottom * wy);
            weight += w;
            cell /= 2.0;
            w *= 0.6;
        }
        sum / weight
    }

    /// A `width` x `height` image whose pixel (u, v) shows texture point `warp(u, v)`, with
    /// intensity `gain * value + offset` (grey levels of 0..=255 at gain 200, offset 28).
    pub fn draw(
        &self,
        width: u32,
        height: u32,
        gain: f64,
        offset: f64,
        warp: impl Fn(f64, f64) -> (f64, f64) + Sync,
    ) -> GrayImage {
        let mut img = GrayImage::new(width, height);
        for (u, v, p) in img.enumerate_pixels_mut() {
            let (x, y) = warp(f64::from(u), f64::from(v));
            let g = gain * self.value(x, y) + offset;
            p.0[0] = g.round().clamp(0.0, 255.0) as u8;
        }
        img
    }
}

/// Default gain of [`Texture::draw`] for 8-bit images.
pub const DEFAULT_GAIN: f64 = 200.0;
/// Default offset of [`Texture::draw`] for 8-bit images.
pub const DEFAULT_OFFSET: f64 = 28.0;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_texture_is_deterministic_varied_and_continuous() {
        let t = Texture::new(3, 24.0);
        assert_eq!(t.value(10.3, 7.1), Texture::new(3, 24.0).value(10.3, 7.1));
        assert_ne!(t.value(10.3, 7.1), Texture::new(4, 24.0).value(10.3, 7.1));
        let img = t.draw(64, 64, DEFAULT_GAIN, DEFAULT_OFFSET, |u, v| (u, v));
        let (lo, hi) = img
            .pixels()
            .fold((255u8, 0u8), |(lo, hi), p| (lo.min(p.0[0]), hi.max(p.0[0])));
        assert!(hi - lo > 100, "contrast {lo}..{hi}");
        // No period at the cells' size: a shift by a whole coarse cell changes the image.
        let moved = t.draw(64, 64, DEFAULT_GAIN, DEFAULT_OFFSET, |u, v| (u + 24.0, v));
        let same = img
            .pixels()
            .zip(moved.pixels())
            .filter(|(a, b)| a.0[0].abs_diff(b.0[0]) < 8)
            .count();
        assert!(same < 64 * 64 / 4, "{same}");
        // Soft edges: a step of 0.01 texture units changes the value by little.
        for i in 0..200 {
            let x = i as f64 * 0.37;
            assert!((t.value(x, 5.0) - t.value(x + 0.01, 5.0)).abs() < 0.02);
        }
    }
}
