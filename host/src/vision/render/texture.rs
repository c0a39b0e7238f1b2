//! Procedural textures rich in corners: seeded rectangles at several scales over a smooth value
//! noise, evaluated analytically at any point of a plane and band-limited to the footprint of the
//! pixel that sees it (finer detail than the footprint fades out instead of aliasing, and
//! rectangle edges are anti-aliased over the footprint).

use serde::{Deserialize, Serialize};

/// Ratio between the cell sizes of two successive rectangle levels.
const LEVEL_RATIO: f32 = 0.47;
/// Probability that a cell of a level holds a rectangle.
const RECT_PROBABILITY: u64 = 70;
/// A level is fully drawn when its cell is at least this many footprints wide, absent below half of it.
const LEVEL_FULL_FOOTPRINTS: f32 = 6.0;
/// Amplitude of the value noise beside the rectangles (of the contrast).
const NOISE_AMPLITUDE: f32 = 0.25;

/// How a plane's surface looks: grey level `mean` +- `contrast` of a seeded pattern of
/// rectangles at `levels` scales, the coarsest cells `scale_m` wide.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Texture {
    /// Seed of the pattern (planes with different seeds look different).
    pub seed: u64,
    /// Mean grey level (0 to 255).
    pub mean: f32,
    /// Half the range of grey levels around the mean.
    pub contrast: f32,
    /// Cell size of the coarsest rectangles [m].
    pub scale_m: f32,
    /// Number of rectangle scales, each [`LEVEL_RATIO`] times the previous (1 to 8).
    pub levels: u32,
}

impl Default for Texture {
    fn default() -> Self {
        Self {
            seed: 1,
            mean: 128.0,
            contrast: 100.0,
            scale_m: 0.6,
            levels: 5,
        }
    }
}

/// A 64-bit mix of the inputs (splitmix64's finaliser over a running sum): the pattern's hash.
fn hash(seed: u64, level: u32, i: i32, j: i32) -> u64 {
    let mut z = seed
        ^ (u64::from(level) << 56)
        ^ ((i as u32 as u64) << 28).wrapping_mul(0x9E37_79B9)
        ^ (j as u32 as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The `k`-th 8-bit field of `h` as a fraction in [0, 1).
fn unit(h: u64, k: u32) -> f32 {
    ((h >> (8 * k)) & 0xFF) as f32 / 256.0
}

/// floor(x) as an integer, without a library call (the baseline x86-64 target has no rounding
/// instruction); exact for |x| < 2^31.
fn floor_i32(x: f32) -> i32 {
    let i = x as i32;
    i - i32::from((i as f32) > x)
}

/// A cheap 32-bit hash of a lattice point (one multiply per input): the value noise's.
fn lattice_hash(seed: u32, i: i32, j: i32) -> u32 {
    let mut h = seed ^ (i as u32).wrapping_mul(0x8DA6_B343) ^ (j as u32).wrapping_mul(0xD816_3841);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2C1B_3C6D);
    h ^ (h >> 12)
}

/// A cell without a rectangle, as (x0, x1, y0, y1, shade) in cell units: its edges are inverted,
/// so its coverage of any footprint inside the cell is 0 (no branch on "is there a rectangle").
const NO_RECT: [f32; 5] = [2.0, -1.0, 2.0, -1.0, 0.0];

/// The rectangle of cell (i, j) of a level as (x0, x1, y0, y1, shade) in cell units,
/// [`NO_RECT`] where the cell holds none.
fn cell_rect(seed: u64, level: u32, i: i32, j: i32) -> [f32; 5] {
    let h = hash(seed, level, i, j);
    if h % 100 >= RECT_PROBABILITY {
        return NO_RECT;
    }
    // A rectangle inside the cell, at least a fifth of it on each side.
    let x0 = 0.05 + 0.4 * unit(h, 1);
    let x1 = x0 + 0.2 + (0.95 - x0 - 0.2) * unit(h, 2);
    let y0 = 0.05 + 0.4 * unit(h, 3);
    let y1 = y0 + 0.2 + (0.95 - y0 - 0.2) * unit(h, 4);
    [x0, x1, y0, y1, unit(h, 5) * 2.0 - 1.0]
}

/// `x` clamped to [`lo`, `hi`] (finite inputs): two selects on their own operand, which compile to
/// one minimum and one maximum instruction, without the NaN handling of [`f32::clamp`].
#[inline]
fn clamp_to(x: f32, lo: f32, hi: f32) -> f32 {
    let below = if x > hi { hi } else { x };
    if below < lo {
        lo
    } else {
        below
    }
}

/// `x` clamped to [0, 1] (see [`clamp_to`]).
#[inline]
fn clamp01(x: f32) -> f32 {
    clamp_to(x, 0.0, 1.0)
}

/// The smaller of `a` and `b` by one comparison.
#[inline]
fn min2(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

/// The value noise's four lattice values around cell (i, j), in [-1, 1].
fn noise_corners(seed: u32, i: i32, j: i32) -> [f32; 4] {
    let corner =
        |di: i32, dj: i32| (lattice_hash(seed, i + di, j + dj) >> 24) as f32 * (2.0 / 255.0) - 1.0;
    [corner(0, 0), corner(1, 0), corner(0, 1), corner(1, 1)]
}

/// Points sampled together by [`PreparedTexture::sample_lanes`].
pub(super) const LANES: usize = 4;

/// The array of `f(k)` over the lanes.
#[inline(always)]
fn lanes(f: impl Fn(usize) -> f32) -> [f32; LANES] {
    std::array::from_fn(f)
}

/// Maximum number of rectangle levels.
const MAX_LEVELS: usize = 8;

/// The last cells a run of samples met, per level, of one texture: neighbouring pixels mostly
/// fall in the same cells, whose hashes are then not recomputed (the values are the same either
/// way).
#[derive(Clone, Debug, Default)]
pub(super) struct SampleCache {
    /// Seed of the texture the entries are of.
    seed: u64,
    /// Bit `level` set: `cells[level]` and `rects[level]` hold a cell; bit [`MAX_LEVELS`]: the
    /// noise entry holds one.
    valid: u32,
    cells: [[i32; 2]; MAX_LEVELS],
    rects: [[f32; 5]; MAX_LEVELS],
    noise_cell: [i32; 2],
    noise: [f32; 4],
}

/// A texture ready to sample: its cell sizes and their inverses, computed once per frame.
#[derive(Clone, Copy, Debug)]
pub(super) struct PreparedTexture {
    seed: u64,
    noise_seed: u32,
    mean: f32,
    contrast: f32,
    levels: usize,
    cell_m: [f32; MAX_LEVELS],
    inv_cell: [f32; MAX_LEVELS],
    noise_cell_m: f32,
    inv_noise_cell: f32,
}

/// A level's weight: 0 below half of [`LEVEL_FULL_FOOTPRINTS`] cells per footprint, rising
/// linearly to 1 at it.
#[inline]
fn level_weight(cells_per_footprint: f32) -> f32 {
    const LOW: f32 = LEVEL_FULL_FOOTPRINTS * 0.5;
    const INV_SPAN: f32 = 1.0 / (LEVEL_FULL_FOOTPRINTS - LEVEL_FULL_FOOTPRINTS * 0.5);
    clamp01((cells_per_footprint - LOW) * INV_SPAN)
}

impl PreparedTexture {
    /// The prepared form of `texture`.
    pub(super) fn new(texture: &Texture) -> Self {
        let levels = texture.levels.clamp(1, MAX_LEVELS as u32) as usize;
        let mut cell_m = [0.0f32; MAX_LEVELS];
        let mut inv_cell = [0.0f32; MAX_LEVELS];
        let mut cell = texture.scale_m;
        for k in 0..levels {
            cell_m[k] = cell;
            inv_cell[k] = 1.0 / cell;
            cell *= LEVEL_RATIO;
        }
        let noise_cell_m = texture.scale_m * 0.5;
        Self {
            seed: texture.seed,
            noise_seed: (texture.seed ^ (texture.seed >> 32)) as u32,
            mean: texture.mean,
            contrast: texture.contrast,
            levels,
            cell_m,
            inv_cell,
            noise_cell_m,
            inv_noise_cell: 1.0 / noise_cell_m,
        }
    }

    /// Makes `cache` this texture's (emptied if it held another's).
    #[inline]
    fn claim(&self, cache: &mut SampleCache) {
        if cache.seed != self.seed {
            cache.seed = self.seed;
            cache.valid = 0;
        }
    }

    /// The value noise's corners of lattice cell `cell`, through `cache`.
    #[inline]
    fn noise_cell(&self, cache: &mut SampleCache, cell: [i32; 2]) -> [f32; 4] {
        const NOISE_BIT: u32 = 1 << MAX_LEVELS;
        if cache.valid & NOISE_BIT == 0 || cache.noise_cell != cell {
            cache.noise = noise_corners(self.noise_seed, cell[0], cell[1]);
            cache.noise_cell = cell;
            cache.valid |= NOISE_BIT;
        }
        cache.noise
    }

    /// The rectangle of cell `cell` of level `level` (see [`cell_rect`]), through `cache`.
    #[inline]
    fn cell(&self, cache: &mut SampleCache, level: usize, cell: [i32; 2]) -> [f32; 5] {
        let bit = 1u32 << level;
        if cache.valid & bit == 0 || cache.cells[level] != cell {
            cache.rects[level] = cell_rect(self.seed, level as u32, cell[0], cell[1]);
            cache.cells[level] = cell;
            cache.valid |= bit;
        }
        cache.rects[level]
    }

    /// The grey levels of [`LANES`] points at once, each exactly what [`Self::sample`] gives:
    /// the same operations in the same order per lane, written over arrays so that they compile
    /// to vector instructions; only the cells' look-ups go lane by lane. A lane whose level is
    /// finer than its footprint adds 0 (its weight is 0), as the single sample stops there.
    #[inline]
    pub(super) fn sample_lanes(
        &self,
        u: &[f32; LANES],
        v: &[f32; LANES],
        footprint_m: &[f32; LANES],
        cache: &mut SampleCache,
    ) -> [f32; LANES] {
        self.claim(cache);
        let inv_footprint = lanes(|k| 1.0 / footprint_m[k].max(1e-5));
        let noise_weight = lanes(|k| level_weight(self.noise_cell_m * inv_footprint[k]));
        let mut value = [0.0f32; LANES];
        if noise_weight.iter().any(|&w| w > 0.0) {
            let nu = lanes(|k| u[k] * self.inv_noise_cell);
            let nv = lanes(|k| v[k] * self.inv_noise_cell);
            let i: [i32; LANES] = std::array::from_fn(|k| floor_i32(nu[k]));
            let j: [i32; LANES] = std::array::from_fn(|k| floor_i32(nv[k]));
            let mut corners = [[0.0f32; 4]; LANES];
            for k in 0..LANES {
                corners[k] = self.noise_cell(cache, [i[k], j[k]]);
            }
            for k in 0..LANES {
                let (a, b) = (nu[k] - i[k] as f32, nv[k] - j[k] as f32);
                let (a, b) = (a * a * (3.0 - 2.0 * a), b * b * (3.0 - 2.0 * b));
                let c = &corners[k];
                let top = c[0] + (c[1] - c[0]) * a;
                let bottom = c[2] + (c[3] - c[2]) * a;
                let n = NOISE_AMPLITUDE * noise_weight[k] * (top + (bottom - top) * b);
                value[k] = if noise_weight[k] > 0.0 { n } else { 0.0 };
            }
        }
        for level in 0..self.levels {
            let cells_per_footprint = lanes(|k| self.cell_m[level] * inv_footprint[k]);
            let weight = lanes(|k| level_weight(cells_per_footprint[k]));
            if weight.iter().all(|&w| w <= 0.0) {
                break;
            }
            let cu = lanes(|k| u[k] * self.inv_cell[level]);
            let cv = lanes(|k| v[k] * self.inv_cell[level]);
            let i: [i32; LANES] = std::array::from_fn(|k| floor_i32(cu[k]));
            let j: [i32; LANES] = std::array::from_fn(|k| floor_i32(cv[k]));
            let mut rect = [[0.0f32; 5]; LANES];
            for k in 0..LANES {
                rect[k] = self.cell(cache, level, [i[k], j[k]]);
            }
            for k in 0..LANES {
                let [x0, x1, y0, y1, shade] = rect[k];
                let (lu, lv) = (cu[k] - i[k] as f32, cv[k] - j[k] as f32);
                let cover_u = clamp01(min2(lu - x0, x1 - lu) * cells_per_footprint[k] + 0.5);
                let cover_v = clamp01(min2(lv - y0, y1 - lv) * cells_per_footprint[k] + 0.5);
                let cover = cover_u * cover_v * weight[k];
                value[k] += (shade - value[k]) * cover;
            }
        }
        lanes(|k| {
            clamp_to(
                self.mean + self.contrast * clamp_to(value[k], -1.0, 1.0),
                0.0,
                255.0,
            )
        })
    }

    /// The grey levels of the points (`u[k]`, `v[k]`) with footprints `footprint_m[k]` into
    /// `out[k]`: [`Self::sample_lanes`] over whole groups of lanes, [`Self::sample`] over the rest.
    pub(super) fn sample_run(
        &self,
        u: &[f32],
        v: &[f32],
        footprint_m: &[f32],
        out: &mut [f32],
        cache: &mut SampleCache,
    ) {
        let n = out.len().min(u.len()).min(v.len()).min(footprint_m.len());
        let whole = n - n % LANES;
        for start in (0..whole).step_by(LANES) {
            let group = |x: &[f32]| -> [f32; LANES] { std::array::from_fn(|k| x[start + k]) };
            let values = self.sample_lanes(&group(u), &group(v), &group(footprint_m), cache);
            out[start..start + LANES].copy_from_slice(&values);
        }
        for k in whole..n {
            out[k] = self.sample(u[k], v[k], footprint_m[k], cache);
        }
    }

    /// The grey level at (u, v) [m] seen by a pixel whose footprint on the plane is
    /// `footprint_m` wide; `cache` holds the cells of the previous samples.
    #[inline]
    pub(super) fn sample(&self, u: f32, v: f32, footprint_m: f32, cache: &mut SampleCache) -> f32 {
        self.claim(cache);
        let inv_footprint = 1.0 / footprint_m.max(1e-5);
        let noise_weight = level_weight(self.noise_cell_m * inv_footprint);
        let mut value = 0.0;
        if noise_weight > 0.0 {
            let (nu, nv) = (u * self.inv_noise_cell, v * self.inv_noise_cell);
            let cell = [floor_i32(nu), floor_i32(nv)];
            let corners = self.noise_cell(cache, cell);
            let (a, b) = (nu - cell[0] as f32, nv - cell[1] as f32);
            // Smoothstep weights: no visible grid of creases.
            let (a, b) = (a * a * (3.0 - 2.0 * a), b * b * (3.0 - 2.0 * b));
            let top = corners[0] + (corners[1] - corners[0]) * a;
            let bottom = corners[2] + (corners[3] - corners[2]) * a;
            value = NOISE_AMPLITUDE * noise_weight * (top + (bottom - top) * b);
        }
        for level in 0..self.levels {
            // Cells per footprint; also the inverse of the footprint in cell units.
            let cells_per_footprint = self.cell_m[level] * inv_footprint;
            let weight = level_weight(cells_per_footprint);
            if weight <= 0.0 {
                break;
            }
            let (cu, cv) = (u * self.inv_cell[level], v * self.inv_cell[level]);
            let cell = [floor_i32(cu), floor_i32(cv)];
            let [x0, x1, y0, y1, shade] = self.cell(cache, level, cell);
            let (lu, lv) = (cu - cell[0] as f32, cv - cell[1] as f32);
            // Coverage of the footprint by the rectangle: linear across its edges (0 in a cell
            // without one).
            let cover_u = clamp01(min2(lu - x0, x1 - lu) * cells_per_footprint + 0.5);
            let cover_v = clamp01(min2(lv - y0, y1 - lv) * cells_per_footprint + 0.5);
            let cover = cover_u * cover_v * weight;
            value += (shade - value) * cover;
        }
        clamp_to(
            self.mean + self.contrast * clamp_to(value, -1.0, 1.0),
            0.0,
            255.0,
        )
    }
}

impl Texture {
    /// The grey level at (u, v) [m] of the plane, seen by a pixel whose footprint on the plane is
    /// `footprint_m` wide.
    pub fn sample(&self, u: f32, v: f32, footprint_m: f32) -> f32 {
        PreparedTexture::new(self).sample(u, v, footprint_m, &mut SampleCache::default())
    }

    /// The grey level at (u, v) [m] seen sharply (a footprint of 0.1 mm).
    pub fn sample_sharp(&self, u: f32, v: f32) -> f32 {
        self.sample(u, v, 1e-4)
    }

    /// This texture with another seed.
    pub fn with_seed(self, seed: u64) -> Self {
        Self { seed, ..self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pattern_is_deterministic_and_varies_with_the_seed() {
        let t = Texture::default();
        let a: Vec<f32> = (0..200)
            .map(|k| t.sample_sharp(k as f32 * 0.013, k as f32 * 0.007))
            .collect();
        let b: Vec<f32> = (0..200)
            .map(|k| t.sample_sharp(k as f32 * 0.013, k as f32 * 0.007))
            .collect();
        assert_eq!(a, b);
        let other = t.with_seed(2);
        let differ = (0..200)
            .filter(|&k| {
                (other.sample_sharp(k as f32 * 0.013, k as f32 * 0.007) - a[k]).abs() > 1.0
            })
            .count();
        assert!(differ > 100, "{differ}");
        // Uses much of the grey range.
        let (lo, hi) = a
            .iter()
            .fold((255.0f32, 0.0f32), |(l, h), &x| (l.min(x), h.max(x)));
        assert!(hi - lo > 100.0, "{lo} {hi}");
    }

    #[test]
    fn lanes_and_runs_give_exactly_the_single_samples() {
        let t = PreparedTexture::new(&Texture::default());
        // Points along a slanted line with footprints from 0.1 mm to 0.5 m, so the lanes of a
        // group stop at different levels.
        let n = 403;
        let u: Vec<f32> = (0..n).map(|k| -1.3 + k as f32 * 0.0071).collect();
        let v: Vec<f32> = (0..n).map(|k| 0.4 + k as f32 * 0.0023).collect();
        let footprint: Vec<f32> = (0..n)
            .map(|k| 1e-4 * 1.021f32.powi(k as i32 % 420))
            .collect();
        let single: Vec<f32> = (0..n)
            .map(|k| t.sample(u[k], v[k], footprint[k], &mut SampleCache::default()))
            .collect();
        let mut run = vec![0.0f32; n];
        t.sample_run(&u, &v, &footprint, &mut run, &mut SampleCache::default());
        assert_eq!(single, run);
        let distinct = single.windows(2).filter(|w| w[0] != w[1]).count();
        assert!(distinct > 150, "{distinct}");
    }

    #[test]
    fn a_wide_footprint_averages_the_detail_away() {
        let t = Texture::default();
        // Seen from far (a 1 m footprint), the pattern fades to the smooth mean.
        let far: Vec<f32> = (0..50)
            .map(|k| t.sample(k as f32 * 0.1, 0.3, 1.0))
            .collect();
        assert!(far.iter().all(|&x| (x - t.mean).abs() < 1.0), "{far:?}");
    }
}
