//! The vision faults of a run applied to the camera frames: which scene points a frame does not
//! see at a time since Start and an arc length of the robot (`[vision_faults]`, docs/scenarios.md).
//! The points a stretch hides and those a drop keeps are drawn once per run.

use super::error::SimError;
use super::render::Frame;
use super::scenario::vision_faults::{Span, VisionFaultsSection};
use rand::seq::index::sample;
use rand::Rng;

/// A set of scene points (by index) and where it applies.
#[derive(Clone, Debug, PartialEq)]
struct Masked {
    span: Span,
    /// Per scene point: hidden while the span applies.
    hidden: Vec<bool>,
}

/// The vision faults of one run.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VisionFaults {
    occlusions: Vec<Span>,
    masks: Vec<Masked>,
}

/// Per point of `n`: true for `k` of them drawn at random (all when `k >= n`).
fn chosen<R: Rng>(rng: &mut R, n: usize, k: usize) -> Vec<bool> {
    let mut out = vec![false; n];
    for i in sample(rng, n, k.min(n)) {
        out[i] = true;
    }
    out
}

impl VisionFaults {
    /// No fault: every frame as rendered.
    pub fn none() -> Self {
        Self::default()
    }

    /// The faults of `section` for a scene of `scene_points` points; the hidden and kept points
    /// are drawn from `rng` (the run's vision-fault stream), the stretches in order, then the drop.
    pub fn build<R: Rng>(
        section: &VisionFaultsSection,
        origin: &str,
        scene_points: usize,
        rng: &mut R,
    ) -> Result<Self, SimError> {
        let mut masks = Vec::new();
        for (span, fraction) in section.lost_spans(origin)? {
            let k = (fraction * scene_points as f64).round() as usize;
            masks.push(Masked {
                span,
                hidden: chosen(rng, scene_points, k),
            });
        }
        if let Some((span, keep)) = section.drop_span(origin)? {
            let kept = chosen(rng, scene_points, keep);
            masks.push(Masked {
                span,
                hidden: kept.iter().map(|k| !k).collect(),
            });
        }
        Ok(Self {
            occlusions: section.occlusion_spans(origin)?,
            masks,
        })
    }

    /// True when there is no fault at all.
    pub fn is_empty(&self) -> bool {
        self.occlusions.is_empty() && self.masks.is_empty()
    }

    /// True when an occlusion hides every point at `t_s` since Start and arc length `s_m`.
    pub fn occluded(&self, t_s: f64, s_m: f64) -> bool {
        self.occlusions.iter().any(|o| o.contains(t_s, s_m))
    }

    /// Removes from `frame` the points not seen at `t_s` since Start and arc length `s_m`;
    /// returns how many seen points it removed.
    pub fn apply(&self, frame: &mut Frame, t_s: f64, s_m: f64) -> usize {
        let all = self.occluded(t_s, s_m);
        let active: Vec<&Masked> = self
            .masks
            .iter()
            .filter(|m| m.span.contains(t_s, s_m))
            .collect();
        if !all && active.is_empty() {
            return 0;
        }
        // A mask covers identities modulo its size (a field scene has more identities than
        // any mask; an explicit scene's identities are below it).
        frame.retain(|id| {
            let hidden = |m: &&Masked| {
                let n = m.hidden.len().max(1) as u64;
                m.hidden.get((id % n) as usize) == Some(&true)
            };
            !(all || active.iter().any(hidden))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Ray;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn frame(n: usize) -> Frame {
        Frame::from_dense(&vec![Some([1.0, 2.0]); n], &vec![Some(Ray::z()); n])
    }

    fn faults(text: &str, seed: u64) -> VisionFaults {
        let section: VisionFaultsSection = toml::from_str(text).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        VisionFaults::build(&section, "t", 12, &mut rng).unwrap()
    }

    #[test]
    fn an_occlusion_hides_every_point_inside_its_window_only() {
        let f = faults("occlusions = [{ from_s = 2.0, to_s = 3.0 }]", 1);
        let mut inside = frame(12);
        assert_eq!(f.apply(&mut inside, 2.5, 100.0), 12);
        assert_eq!(inside.seen(), 0);
        let mut after = frame(12);
        assert_eq!(f.apply(&mut after, 3.0, 100.0), 0);
        assert_eq!(after.seen(), 12);
        assert!(VisionFaults::none().is_empty() && !f.is_empty());
    }

    #[test]
    fn a_stretch_hides_its_fraction_and_a_drop_keeps_its_count() {
        let f = faults(
            "points_lost = [{ from_m = 1.0, to_m = 2.0, fraction = 0.25 }]\n\
             point_drop = { from_m = 5.0, keep_points = 4 }",
            7,
        );
        let mut a = frame(12);
        assert_eq!(f.apply(&mut a, 0.0, 1.5), 3);
        let mut b = frame(12);
        assert_eq!(f.apply(&mut b, 0.0, 2.5), 0);
        // The same points at every frame of the stretch.
        let mut c = frame(12);
        f.apply(&mut c, 9.0, 1.9);
        assert_eq!(a, c);
        let mut d = frame(12);
        f.apply(&mut d, 0.0, 40.0);
        assert_eq!(d.seen(), 4);
        // A point already unseen is not counted as removed.
        let mut e = frame(12);
        e.retain(|id| id != 0);
        assert_eq!(f.apply(&mut e, 0.0, 40.0) + e.seen(), 11);
    }

    #[test]
    fn the_points_follow_the_seed() {
        let text = "points_lost = [{ from_m = 0.0, to_m = 1.0, fraction = 0.5 }]";
        let hidden = |seed| {
            let mut fr = frame(12);
            faults(text, seed).apply(&mut fr, 0.0, 0.5);
            (0..12).map(|id| !fr.sees(id)).collect::<Vec<_>>()
        };
        assert_eq!(hidden(3), hidden(3));
        assert!((1..10).any(|s| hidden(s) != hidden(3)));
    }
}
