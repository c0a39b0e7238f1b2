//! Ray casting against a scene's rectangles: the per-frame form of the rectangles (relative to the
//! camera, single precision), the culling of rectangles per image tile, and the exact hit of one
//! ray for ground truth.

use super::pose::CameraPose;
use super::scene::TexturedScene;
use super::texture::{PreparedTexture, SampleCache};
use nalgebra::Vector3;

/// Side of the square image tiles over which the rectangles are culled [px].
pub(super) const TILE_PX: usize = 16;
/// Smallest |cos| of the incidence used to widen a pixel's footprint on a plane.
const MIN_INCIDENCE_COS: f32 = 0.15;
/// Nearest accepted hit [m].
const MIN_DISTANCE_M: f32 = 1e-4;

/// A rectangle seen from one camera centre, in world axes relative to the centre (f32).
#[derive(Clone, Copy, Debug)]
pub(super) struct FrameRect {
    normal: [f32; 3],
    u_axis: [f32; 3],
    v_axis: [f32; 3],
    /// n . (corner - centre).
    plane_offset: f32,
    /// u . (centre - corner), v . (centre - corner).
    centre_uv: [f32; 2],
    size: [f32; 2],
    /// The corner relative to the camera, and the two edges from it (axis times size).
    corner: [f32; 3],
    edges: [[f32; 3]; 2],
    /// Distance from the camera to the nearest point of the rectangle [m].
    pub(super) near_m: f32,
    /// Bounding sphere: centre relative to the camera, radius.
    sphere_centre: [f32; 3],
    sphere_radius: f32,
    texture: PreparedTexture,
}

fn f3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn dot(a: &[f32; 3], b: &[f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The scene's rectangles as seen from `centre_m`.
pub(super) fn frame_rects(scene: &TexturedScene, centre_m: &Vector3<f64>) -> Vec<FrameRect> {
    scene
        .rects
        .iter()
        .map(|r| {
            let rel = r.corner_m - centre_m;
            let n = r.normal();
            let mid = rel + r.u_axis * (0.5 * r.size_m[0]) + r.v_axis * (0.5 * r.size_m[1]);
            FrameRect {
                normal: f3(&n),
                u_axis: f3(&r.u_axis),
                v_axis: f3(&r.v_axis),
                plane_offset: n.dot(&rel) as f32,
                centre_uv: [-r.u_axis.dot(&rel) as f32, -r.v_axis.dot(&rel) as f32],
                size: [r.size_m[0] as f32, r.size_m[1] as f32],
                corner: f3(&rel),
                edges: [f3(&(r.u_axis * r.size_m[0])), f3(&(r.v_axis * r.size_m[1]))],
                near_m: nearest_distance_m(r, &rel) as f32,
                sphere_centre: f3(&mid),
                sphere_radius: (0.5 * r.size_m[0].hypot(r.size_m[1])) as f32,
                texture: PreparedTexture::new(&r.texture),
            }
        })
        .collect()
}

/// Distance from the camera to the nearest point of the rectangle `r` whose corner is at `rel`
/// from the camera [m].
fn nearest_distance_m(r: &super::scene::TexturedRect, rel: &Vector3<f64>) -> f64 {
    // The camera in the rectangle's coordinates, clamped onto it.
    let a = (-r.u_axis.dot(rel)).clamp(0.0, r.size_m[0]);
    let b = (-r.v_axis.dot(rel)).clamp(0.0, r.size_m[1]);
    (rel + r.u_axis * a + r.v_axis * b).norm()
}

/// Whether a rectangle may be seen in the cone of directions around the unit `axis` whose
/// half-angle has cosine `cos_half` and sine `sin_half` (`None` for a half-angle of more than
/// 90 degrees): its bounding sphere meets the cone, the cone reaches the side of the camera
/// where the rectangle's plane lies, and the direction of some point of the rectangle lies in it.
pub(super) fn rect_meets_cone(
    rect: &FrameRect,
    axis: &[f32; 3],
    cos_half: f32,
    sin_half: Option<f32>,
) -> bool {
    if let Some(sin_half) = sin_half {
        // Directions towards the plane: d . n has the sign of the plane's offset. The cone misses
        // that half-space when its axis is more than 90 degrees + half-angle from it.
        let towards = dot(&rect.normal, axis) * rect.plane_offset.signum();
        if rect.plane_offset != 0.0 && towards < -sin_half {
            return false;
        }
    }
    let c = &rect.sphere_centre;
    let dist = dot(c, c).sqrt();
    if dist <= rect.sphere_radius {
        return true;
    }
    // a: angle between the axis and the sphere's centre; r: the sphere's angular radius.
    let cos_a = dot(c, axis) / dist;
    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
    let sin_r = rect.sphere_radius / dist;
    let cos_r = (1.0 - sin_r * sin_r).max(0.0).sqrt();
    // The axis points into the sphere (a <= r), or the cone reaches it: a - r <= half.
    if !(cos_a >= cos_r || cos_a * cos_r + sin_a * sin_r >= cos_half) {
        return false;
    }
    // The camera is outside the bounding sphere: no point of the rectangle is at it.
    max_cos_to_rect(rect, axis) >= cos_half - CONE_SLACK_COS
}

/// Allowance on a cosine for the rounding of [`max_cos_to_rect`] (f32): far below the widening
/// of a tile's cone by its pixels' size, so a rectangle a pixel of the tile sees is never culled.
const CONE_SLACK_COS: f32 = 2e-6;

/// The largest cosine of the angle between the unit `axis` and the direction of a point of the
/// rectangle (the camera outside it): 1 where the axis meets it, otherwise the largest over its
/// four edges.
fn max_cos_to_rect(rect: &FrameRect, axis: &[f32; 3]) -> f32 {
    if hit_rect(rect, axis, f32::INFINITY).is_some() {
        return 1.0;
    }
    let [e_u, e_v] = rect.edges;
    let c = rect.corner;
    let far = [
        c[0] + e_u[0] + e_v[0],
        c[1] + e_u[1] + e_v[1],
        c[2] + e_u[2] + e_v[2],
    ];
    let minus = |e: &[f32; 3]| [-e[0], -e[1], -e[2]];
    [(c, e_u), (c, e_v), (far, minus(&e_u)), (far, minus(&e_v))]
        .iter()
        .map(|(p, e)| max_cos_to_segment(p, e, axis))
        .fold(-1.0, |m, x| if x > m { x } else { m })
}

/// The largest cosine of the angle between the unit `axis` and the direction of a point
/// `p + s e`, s in [0, 1] (none of them at the camera). The cosine's derivative in s vanishes
/// at one s (the numerator of the derivative is linear in s); the largest value is there or at
/// an end.
fn max_cos_to_segment(p: &[f32; 3], e: &[f32; 3], axis: &[f32; 3]) -> f32 {
    let cos_at = |s: f32| {
        let q = [p[0] + s * e[0], p[1] + s * e[1], p[2] + s * e[2]];
        dot(axis, &q) / dot(&q, &q).sqrt()
    };
    let (ap, ae, pe, pp, ee) = (dot(axis, p), dot(axis, e), dot(p, e), dot(p, p), dot(e, e));
    let denom = ae * pe - ap * ee;
    let ends = {
        let (a, b) = (cos_at(0.0), cos_at(1.0));
        if a > b {
            a
        } else {
            b
        }
    };
    if denom == 0.0 {
        return ends;
    }
    let s = (ap * pe - ae * pp) / denom;
    if s > 0.0 && s < 1.0 {
        let m = cos_at(s);
        if m > ends {
            return m;
        }
    }
    ends
}

/// Distance along the unit world direction `d` to the rectangle `r`, with its texture
/// coordinates and |cos| of the incidence, if hit nearer than `best_t`.
#[inline]
fn hit_rect(r: &FrameRect, d: &[f32; 3], best_t: f32) -> Option<(f32, f32, f32, f32)> {
    let denom = dot(&r.normal, d);
    if denom == 0.0 {
        return None;
    }
    let t = r.plane_offset / denom;
    if !(t > MIN_DISTANCE_M && t < best_t) {
        return None;
    }
    let a = r.centre_uv[0] + t * dot(&r.u_axis, d);
    let b = r.centre_uv[1] + t * dot(&r.v_axis, d);
    ((0.0..=r.size[0]).contains(&a) && (0.0..=r.size[1]).contains(&b)).then_some((
        t,
        a,
        b,
        denom.abs(),
    ))
}

/// What a pixel of a row sees before its texture is sampled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Seen {
    /// The pixel does not lift: black.
    Nothing,
    /// The ray hits no rectangle: the scene's background.
    Background,
    /// The ray hits this rectangle first.
    Rect(u32),
}

/// The first of the rectangles `candidates` of `rects` (in increasing [`FrameRect::near_m`])
/// that the world direction `d` (unit) from the camera meets, as (index, distance, texture
/// coordinates a and b, |cos| of the incidence). `hint` is the rectangle the previous pixel hit
/// (tried first: neighbours mostly see the same one), updated to this pixel's.
#[inline]
fn first_hit(
    rects: &[FrameRect],
    candidates: &[u32],
    d: &[f32; 3],
    hint: &mut Option<u32>,
) -> Option<(u32, f32, f32, f32, f32)> {
    let mut best_t = f32::INFINITY;
    let mut best: Option<(u32, f32, f32, f32)> = None;
    if let Some(k) = *hint {
        if let Some((t, a, b, cos)) = hit_rect(&rects[k as usize], d, best_t) {
            best_t = t;
            best = Some((k, a, b, cos));
        }
    }
    for &k in candidates {
        let r = &rects[k as usize];
        if r.near_m >= best_t {
            break; // this and every later candidate lie beyond the hit
        }
        if Some(k) == *hint {
            continue;
        }
        if let Some((t, a, b, cos)) = hit_rect(r, d, best_t) {
            best_t = t;
            best = Some((k, a, b, cos));
        }
    }
    *hint = best.map(|b| b.0);
    best.map(|(k, a, b, cos)| (k, best_t, a, b, cos))
}

/// Per-row buffers of [`shade_row`], reused from row to row.
#[derive(Clone, Debug, Default)]
pub(super) struct RowScratch {
    seen: Vec<Seen>,
    a: Vec<f32>,
    b: Vec<f32>,
    footprint_m: Vec<f32>,
}

/// One image row's grey levels into `out`: pixel `x` looks along the canonical ray `rays[x]`
/// (`None`: black), rotated into the world by `r` (row-major), through the rectangles
/// `candidates[x / TILE_PX]` of `rects` (in increasing [`FrameRect::near_m`]), with an angular
/// size of `spread_rad[x]`; `background` where it hits nothing. First every pixel's hit, then
/// the textures along each run of pixels that hit the same rectangle, several points at once.
#[allow(clippy::too_many_arguments)]
pub(super) fn shade_row(
    rects: &[FrameRect],
    candidates: &[Vec<u32>],
    rays: &[Option<[f32; 3]>],
    spread_rad: &[f32],
    r: &[[f32; 3]; 3],
    background: f32,
    out: &mut [f32],
    scratch: &mut RowScratch,
) {
    let n = out.len().min(rays.len()).min(spread_rad.len());
    scratch.seen.clear();
    scratch.a.clear();
    scratch.b.clear();
    scratch.footprint_m.clear();
    let mut hint = None;
    for x in 0..n {
        let (seen, a, b, footprint) = match rays[x] {
            None => (Seen::Nothing, 0.0, 0.0, 0.0),
            Some(c) => {
                let d = [
                    r[0][0] * c[0] + r[0][1] * c[1] + r[0][2] * c[2],
                    r[1][0] * c[0] + r[1][1] * c[1] + r[1][2] * c[2],
                    r[2][0] * c[0] + r[2][1] * c[1] + r[2][2] * c[2],
                ];
                let list = candidates.get(x / TILE_PX).map_or(&[][..], |l| &l[..]);
                match first_hit(rects, list, &d, &mut hint) {
                    Some((k, t, a, b, cos)) => (
                        Seen::Rect(k),
                        a,
                        b,
                        t * spread_rad[x] / cos.max(MIN_INCIDENCE_COS),
                    ),
                    None => (Seen::Background, 0.0, 0.0, 0.0),
                }
            }
        };
        scratch.seen.push(seen);
        scratch.a.push(a);
        scratch.b.push(b);
        scratch.footprint_m.push(footprint);
    }
    let mut cache = SampleCache::default();
    let mut x = 0;
    while x < n {
        let seen = scratch.seen[x];
        let end = (x + 1..n).find(|&e| scratch.seen[e] != seen).unwrap_or(n);
        match seen {
            Seen::Nothing => out[x..end].fill(0.0),
            Seen::Background => out[x..end].fill(background),
            Seen::Rect(k) => rects[k as usize].texture.sample_run(
                &scratch.a[x..end],
                &scratch.b[x..end],
                &scratch.footprint_m[x..end],
                &mut out[x..end],
                &mut cache,
            ),
        }
        x = end;
    }
}

/// Where a ray from the camera meets the scene first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Index of the rectangle in the scene.
    pub rect: usize,
    /// The world point [m].
    pub point_m: Vector3<f64>,
    /// Distance from the camera centre along the unit ray [m].
    pub distance_m: f64,
    /// Texture coordinates on the rectangle [m].
    pub uv_m: [f64; 2],
}

/// The first rectangle of `scene` that the canonical-frame ray `ray_canonical` from the camera at
/// `pose` meets (double precision: ground truth for tests and tracking).
pub fn trace(
    scene: &TexturedScene,
    pose: &CameraPose,
    ray_canonical: &Vector3<f64>,
) -> Option<Hit> {
    let norm = ray_canonical.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return None;
    }
    let d = pose.world_direction(&(ray_canonical / norm));
    let mut best: Option<Hit> = None;
    for (k, r) in scene.rects.iter().enumerate() {
        let n = r.normal();
        let denom = n.dot(&d);
        if denom == 0.0 {
            continue;
        }
        let t = n.dot(&(r.corner_m - pose.centre_m)) / denom;
        if !(t > f64::from(MIN_DISTANCE_M) && best.is_none_or(|b| t < b.distance_m)) {
            continue;
        }
        let p = pose.centre_m + d * t;
        let rel = p - r.corner_m;
        let (a, b) = (rel.dot(&r.u_axis), rel.dot(&r.v_axis));
        if (0.0..=r.size_m[0]).contains(&a) && (0.0..=r.size_m[1]).contains(&b) {
            best = Some(Hit {
                rect: k,
                point_m: p,
                distance_m: t,
                uv_m: [a, b],
            });
        }
    }
    best
}
