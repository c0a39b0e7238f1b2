//! `[vision_faults]`: what the camera stops seeing during a run (docs/scenarios.md, method.md
//! §7.13). Occlusion windows hide every scene point; a stretch of the path hides a fraction of
//! them; a drop keeps only a few points from some moment on. Which points a stretch hides and
//! which a drop keeps is drawn once per run from the run's vision-fault seed stream
//! ([`crate::sim::vision_faults::VisionFaults::build`]).

use super::checks::{finite, non_negative, probability};
use crate::sim::error::SimError;
use serde::{Deserialize, Serialize};

/// A window of time since Start (`from_s`, `to_s`) or of arc length along the taught path
/// (`from_m`, `to_m`, the robot's closest path point), half open: `[from, to)`. Exactly one of
/// the two pairs is given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultWindow {
    /// Start, time since Start [s].
    pub from_s: Option<f64>,
    /// End, time since Start [s].
    pub to_s: Option<f64>,
    /// Start, arc length [m].
    pub from_m: Option<f64>,
    /// End, arc length [m].
    pub to_m: Option<f64>,
}

/// Where a checked [`FaultWindow`] or the start of a drop lies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Span {
    /// `[from_s, to_s)` of time since Start [s].
    Time {
        /// Start [s].
        from_s: f64,
        /// End [s].
        to_s: f64,
    },
    /// `[from_m, to_m)` of arc length [m].
    Arc {
        /// Start [m].
        from_m: f64,
        /// End [m].
        to_m: f64,
    },
}

impl Span {
    /// True when the time `t_s` since Start or the arc length `s_m` is in the span.
    pub fn contains(&self, t_s: f64, s_m: f64) -> bool {
        match *self {
            Span::Time { from_s, to_s } => (from_s..to_s).contains(&t_s),
            Span::Arc { from_m, to_m } => (from_m..to_m).contains(&s_m),
        }
    }
}

/// Checks a start/end pair named `field.from_x`, `field.to_x`: finite, start >= 0, end > start.
fn pair(origin: &str, field: &str, unit: &str, from: f64, to: f64) -> Result<(f64, f64), SimError> {
    non_negative(origin, &format!("{field}.from_{unit}"), from)?;
    finite(origin, &format!("{field}.to_{unit}"), to)?;
    if to <= from {
        return Err(SimError::field(
            origin,
            &format!("{field}.to_{unit}"),
            format!("= {to} must be > from_{unit} = {from}"),
        ));
    }
    Ok((from, to))
}

impl FaultWindow {
    /// The span of the window; `field` names it in errors (`vision_faults.occlusions[0]`).
    pub fn span(&self, origin: &str, field: &str) -> Result<Span, SimError> {
        match (self.from_s, self.to_s, self.from_m, self.to_m) {
            (Some(from), Some(to), None, None) => {
                let (from_s, to_s) = pair(origin, field, "s", from, to)?;
                Ok(Span::Time { from_s, to_s })
            }
            (None, None, Some(from), Some(to)) => {
                let (from_m, to_m) = pair(origin, field, "m", from, to)?;
                Ok(Span::Arc { from_m, to_m })
            }
            _ => Err(SimError::field(
                origin,
                field,
                "needs either from_s and to_s (time since Start) or from_m and to_m (arc length), \
                 not both",
            )),
        }
    }
}

/// A stretch of the path where a fraction of the scene points is not seen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointsLost {
    /// Start of the stretch, arc length [m].
    pub from_m: f64,
    /// End of the stretch, arc length [m].
    pub to_m: f64,
    /// Fraction of the scene points hidden there, 0 to 1 (rounded to whole points).
    pub fraction: f64,
}

/// From some moment on, only a few scene points are seen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointDrop {
    /// From this time since Start on [s] (or give `from_m`).
    pub from_s: Option<f64>,
    /// From this arc length on [m] (or give `from_s`).
    pub from_m: Option<f64>,
    /// Scene points kept (all, if the scene has no more).
    pub keep_points: usize,
}

impl PointDrop {
    /// The span from the drop's start on; `field` names it in errors.
    pub fn span(&self, origin: &str, field: &str) -> Result<Span, SimError> {
        match (self.from_s, self.from_m) {
            (Some(from_s), None) => {
                non_negative(origin, &format!("{field}.from_s"), from_s)?;
                Ok(Span::Time {
                    from_s,
                    to_s: f64::INFINITY,
                })
            }
            (None, Some(from_m)) => {
                non_negative(origin, &format!("{field}.from_m"), from_m)?;
                Ok(Span::Arc {
                    from_m,
                    to_m: f64::INFINITY,
                })
            }
            _ => Err(SimError::field(
                origin,
                field,
                "needs either from_s (time since Start) or from_m (arc length), not both",
            )),
        }
    }
}

/// The vision faults of a scenario (none by default).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VisionFaultsSection {
    /// Windows in which no scene point is seen.
    pub occlusions: Vec<FaultWindow>,
    /// Stretches of the path where a fraction of the points is not seen.
    pub points_lost: Vec<PointsLost>,
    /// A sudden drop of the number of points seen.
    pub point_drop: Option<PointDrop>,
}

impl VisionFaultsSection {
    /// True when the section asks for no fault.
    pub fn is_empty(&self) -> bool {
        self.occlusions.is_empty() && self.points_lost.is_empty() && self.point_drop.is_none()
    }

    /// The occlusion spans, checked.
    pub fn occlusion_spans(&self, origin: &str) -> Result<Vec<Span>, SimError> {
        (0..)
            .zip(&self.occlusions)
            .map(|(i, w)| w.span(origin, &format!("vision_faults.occlusions[{i}]")))
            .collect()
    }

    /// The stretches of lost points as (span, fraction), checked.
    pub fn lost_spans(&self, origin: &str) -> Result<Vec<(Span, f64)>, SimError> {
        (0..)
            .zip(&self.points_lost)
            .map(|(i, p)| {
                let field = format!("vision_faults.points_lost[{i}]");
                let (from_m, to_m) = pair(origin, &field, "m", p.from_m, p.to_m)?;
                probability(origin, &format!("{field}.fraction"), p.fraction)?;
                Ok((Span::Arc { from_m, to_m }, p.fraction))
            })
            .collect()
    }

    /// The drop as (span from its start on, points kept), checked.
    pub fn drop_span(&self, origin: &str) -> Result<Option<(Span, usize)>, SimError> {
        self.point_drop
            .map(|d| {
                d.span(origin, "vision_faults.point_drop")
                    .map(|s| (s, d.keep_points))
            })
            .transpose()
    }

    /// Checks every window, fraction and drop.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        self.occlusion_spans(origin)?;
        self.lost_spans(origin)?;
        self.drop_span(origin)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<VisionFaultsSection, String> {
        let s: VisionFaultsSection = toml::from_str(text).map_err(|e| e.to_string())?;
        s.check("f.toml").map_err(|e| e.to_string())?;
        Ok(s)
    }

    #[test]
    fn windows_by_time_or_arc_length() {
        let s = parse(
            "occlusions = [{ from_s = 20.0, to_s = 23.0 }, { from_m = 5.0, to_m = 6.5 }]\n\
             points_lost = [{ from_m = 1.0, to_m = 2.0, fraction = 0.5 }]\n\
             point_drop = { from_m = 30.0, keep_points = 6 }\n",
        )
        .unwrap();
        let spans = s.occlusion_spans("f").unwrap();
        assert!(spans[0].contains(20.0, 0.0) && !spans[0].contains(23.0, 0.0));
        assert!(spans[1].contains(0.0, 6.0) && !spans[1].contains(6.0, 4.9));
        let (drop, keep) = s.drop_span("f").unwrap().unwrap();
        assert_eq!(keep, 6);
        assert!(drop.contains(0.0, 1e6) && !drop.contains(1e6, 29.9));
        assert!(parse("").unwrap().is_empty());
    }

    #[test]
    fn bad_values_name_the_field() {
        let cases = [
            (
                "occlusions = [{ from_s = 2.0, to_s = 1.0 }]",
                "vision_faults.occlusions[0].to_s",
            ),
            (
                "occlusions = [{ from_s = 1.0, to_s = 2.0 }, { from_m = -1.0, to_m = 2.0 }]",
                "vision_faults.occlusions[1].from_m",
            ),
            (
                "occlusions = [{ from_s = 1.0, to_m = 2.0 }]",
                "vision_faults.occlusions[0]",
            ),
            (
                "points_lost = [{ from_m = 1.0, to_m = 2.0, fraction = 1.5 }]",
                "vision_faults.points_lost[0].fraction",
            ),
            (
                "points_lost = [{ from_m = 1.0, to_m = nan, fraction = 0.5 }]",
                "vision_faults.points_lost[0].to_m",
            ),
            (
                "point_drop = { from_s = 1.0, from_m = 2.0, keep_points = 3 }",
                "vision_faults.point_drop",
            ),
            ("occlusions = [{ from_s = 1.0, until = 2.0 }]", "until"),
        ];
        for (text, field) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.contains(field), "{text}: {e}");
        }
    }
}
