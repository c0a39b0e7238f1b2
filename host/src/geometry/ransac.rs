//! A generic, seeded RANSAC (MSAC scoring, adaptive iteration count, refit on the inliers).
//!
//! Minimal samples: 3 pairs for the planar essential matrix (4 unknowns up to scale, one equation per
//! pair), 8 for the 8-point one, 7 triplets for the full trifocal tensor (4 equations each, 26 unknowns)
//! and 3 for the planar one (4 equations each, 11 unknowns). Minimal samples make the adaptive count
//! small: with 12 clean points the first sample already explains every point and the loop stops at once.
//! Residuals are angles on the sphere (radians), so one threshold works for any camera.
//! Every new best model is refitted on its inliers at once (local optimisation): with noisy minimal
//! samples this is what lets the adaptive count stop after a few samples.
//! The same seed gives the same result: the sampler is a ChaCha8 stream seeded from the options.

use super::{Conditioning, GeometryError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A model with the conditioning of the system it was solved from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fit<M> {
    /// The estimated model.
    pub model: M,
    /// Conditioning of the stacked linear system.
    pub conditioning: Conditioning,
}

/// What RANSAC needs from an estimator.
pub trait RansacProblem {
    /// The estimated model.
    type Model;
    /// Number of correspondences.
    fn len(&self) -> usize;
    /// Whether there are no correspondences.
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Size of a minimal sample.
    fn min_sample(&self) -> usize;
    /// Fits a model to the correspondences `indices`; `None` if they are degenerate.
    fn fit(&self, indices: &[usize]) -> Option<Fit<Self::Model>>;
    /// Angular residual (radians) of correspondence `index` under `model`.
    fn residual_rad(&self, model: &Self::Model, index: usize) -> f64;
}

/// RANSAC settings (serde: a scenario file may carry them).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RansacOptions {
    /// Inlier threshold on the angular residual (radians). Set it to about 3x the residual's spread:
    /// on the paper's 6.2 camera (about 2 mrad per pixel near the zenith) 1 px of noise gives a TT
    /// transfer residual of about 6 mrad RMS and an EG residual of about 2 mrad, hence the default 0.02.
    pub threshold_rad: f64,
    /// Probability of drawing at least one all-inlier sample, for the adaptive iteration count.
    pub confidence: f64,
    /// Hard cap on the number of samples.
    pub max_iterations: usize,
    /// Samples drawn even when the adaptive count says fewer suffice.
    pub min_iterations: usize,
    /// Fraction of correspondences that must be inliers of the final model.
    pub min_inlier_fraction: f64,
    /// Rounds of "refit on the inliers, re-select the inliers" for each new best model (0: keep the
    /// minimal-sample model; `inliers` are then those within the threshold of it).
    pub refit_rounds: usize,
    /// Seed of the sampler.
    pub seed: u64,
}

impl Default for RansacOptions {
    fn default() -> Self {
        RansacOptions {
            threshold_rad: 0.02,
            confidence: 0.99,
            max_iterations: 500,
            min_iterations: 1,
            min_inlier_fraction: 0.5,
            refit_rounds: 3,
            seed: 0,
        }
    }
}

/// The result of [`ransac`].
#[derive(Debug, Clone, PartialEq)]
pub struct RansacOutcome<M> {
    /// The model refitted on `inliers`.
    pub fit: Fit<M>,
    /// Indices of the correspondences the model was refitted on (increasing).
    pub inliers: Vec<usize>,
    /// Samples drawn.
    pub iterations: usize,
}

/// Samples needed to draw an all-inlier minimal sample of size `s` with probability `confidence`
/// when a fraction `w` of the data are inliers.
fn adaptive_iterations(w: f64, s: usize, confidence: f64, cap: usize) -> usize {
    let all_inliers = w.powi(s as i32);
    if all_inliers >= 1.0 {
        return 1;
    }
    let n = (1.0 - confidence).ln() / (1.0 - all_inliers).ln();
    if n.is_finite() && n >= 0.0 {
        (n.ceil() as usize).clamp(1, cap)
    } else {
        cap
    }
}

/// Indices whose residual is below the threshold, and the MSAC cost sum(min(r^2, t^2)).
fn score<P: RansacProblem>(
    problem: &P,
    model: &P::Model,
    threshold: f64,
    out: &mut Vec<usize>,
) -> f64 {
    out.clear();
    let t2 = threshold * threshold;
    let mut cost = 0.0;
    for i in 0..problem.len() {
        let r = problem.residual_rad(model, i);
        if r < threshold {
            out.push(i);
            cost += r * r;
        } else {
            cost += t2;
        }
    }
    cost
}

/// Local optimisation: refit on the inliers and re-select them, until the set stops changing or
/// `rounds` refits were made. Returns the model, the set it was fitted on (or, with no refit, the
/// inliers of `fit`) and its MSAC cost.
fn refine<P: RansacProblem>(
    problem: &P,
    fit: Fit<P::Model>,
    inliers: Vec<usize>,
    cost: f64,
    opts: &RansacOptions,
    scratch: &mut Vec<usize>,
) -> (Fit<P::Model>, Vec<usize>, f64) {
    let (mut fit, mut set, mut cost) = (fit, inliers, cost);
    for round in 0..opts.refit_rounds {
        if set.len() < problem.min_sample() {
            break;
        }
        let Some(refit) = problem.fit(&set) else {
            break;
        };
        cost = score(problem, &refit.model, opts.threshold_rad, scratch);
        fit = refit;
        let converged = *scratch == set;
        if converged || scratch.len() < problem.min_sample() || round + 1 == opts.refit_rounds {
            break;
        }
        core::mem::swap(&mut set, scratch);
    }
    (fit, set, cost)
}

/// Runs RANSAC on `problem`: minimal samples scored by MSAC (sum of min(r^2, t^2)); every new best
/// model is refined at once by refitting on its inliers (local optimisation, `refit_rounds` rounds),
/// and the adaptive iteration count follows the refined inlier ratio.
///
/// Errors: [`GeometryError::TooFewPoints`] below a minimal sample, [`GeometryError::Degenerate`] if no
/// sample could be fitted, [`GeometryError::NoConsensus`] if the best model has fewer inliers than
/// `min_inlier_fraction` of the data (or than a minimal sample), [`GeometryError::NonFinite`] for a
/// non-finite threshold.
pub fn ransac<P: RansacProblem>(
    problem: &P,
    opts: &RansacOptions,
) -> Result<RansacOutcome<P::Model>, GeometryError> {
    let n = problem.len();
    let s = problem.min_sample();
    if n < s || s == 0 {
        return Err(GeometryError::TooFewPoints {
            needed: s.max(1),
            got: n,
        });
    }
    if !(opts.threshold_rad.is_finite() && opts.threshold_rad > 0.0) {
        return Err(GeometryError::NonFinite);
    }
    let needed = s.max((opts.min_inlier_fraction.clamp(0.0, 1.0) * n as f64).ceil() as usize);
    let cap = opts.max_iterations.max(1);
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    let mut pool: Vec<usize> = (0..n).collect();
    let mut inliers = Vec::with_capacity(n);
    let mut scratch = Vec::with_capacity(n);
    let mut best: Option<(Fit<P::Model>, Vec<usize>, f64)> = None;
    let mut required = cap;
    let mut iterations = 0;
    while iterations < cap && (iterations < opts.min_iterations || iterations < required) {
        iterations += 1;
        // Partial Fisher-Yates: the first s entries of the pool are a uniform sample.
        for i in 0..s {
            let j = rng.random_range(i..n);
            pool.swap(i, j);
        }
        let Some(fit) = problem.fit(&pool[..s]) else {
            continue;
        };
        let cost = score(problem, &fit.model, opts.threshold_rad, &mut inliers);
        if best.as_ref().is_some_and(|(_, _, c)| cost >= *c) {
            continue;
        }
        let candidate = core::mem::replace(&mut inliers, Vec::with_capacity(n));
        let refined = refine(problem, fit, candidate, cost, opts, &mut scratch);
        if best.as_ref().is_none_or(|(_, _, c)| refined.2 < *c) {
            required =
                adaptive_iterations(refined.1.len() as f64 / n as f64, s, opts.confidence, cap);
            best = Some(refined);
        }
    }
    let (fit, set, _) = best.ok_or(GeometryError::Degenerate)?;
    if set.len() < needed {
        return Err(GeometryError::NoConsensus {
            inliers: set.len(),
            needed,
        });
    }
    Ok(RansacOutcome {
        fit,
        inliers: set,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Toy problem: lines through the origin in the plane, y = a x, residual = angle.
    struct Lines(Vec<[f64; 2]>);

    impl RansacProblem for Lines {
        type Model = f64;
        fn len(&self) -> usize {
            self.0.len()
        }
        fn min_sample(&self) -> usize {
            1
        }
        fn fit(&self, idx: &[usize]) -> Option<Fit<f64>> {
            let (sxy, sxx) = idx.iter().fold((0.0, 0.0), |(a, b), &i| {
                (
                    a + self.0[i][0] * self.0[i][1],
                    b + self.0[i][0] * self.0[i][0],
                )
            });
            (sxx > 0.0).then(|| Fit {
                model: sxy / sxx,
                conditioning: Conditioning {
                    smallest_over_next: 0.0,
                    next_over_largest: 1.0,
                },
            })
        }
        fn residual_rad(&self, a: &f64, i: usize) -> f64 {
            (self.0[i][1].atan2(self.0[i][0]) - a.atan()).abs()
        }
    }

    #[test]
    fn finds_the_line_despite_outliers_and_is_deterministic() {
        let mut pts: Vec<[f64; 2]> = (1..=10).map(|i| [i as f64, 0.5 * i as f64]).collect();
        pts.extend([[1.0, -3.0], [2.0, 5.0], [-1.0, 4.0], [3.0, 0.0]]);
        let problem = Lines(pts);
        let opts = RansacOptions {
            threshold_rad: 1e-3,
            seed: 11,
            ..Default::default()
        };
        let a = ransac(&problem, &opts).unwrap();
        assert!((a.fit.model - 0.5).abs() < 1e-12);
        assert_eq!(a.inliers, (0..10).collect::<Vec<_>>());
        let b = ransac(&problem, &opts).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn errors() {
        let problem = Lines(vec![[1.0, 1.0], [1.0, -1.0], [1.0, 3.0], [-2.0, 1.0]]);
        let opts = RansacOptions {
            threshold_rad: 1e-3,
            ..Default::default()
        };
        assert!(matches!(
            ransac(&problem, &opts),
            Err(GeometryError::NoConsensus {
                inliers: 1,
                needed: 2
            })
        ));
        assert_eq!(
            ransac(&Lines(vec![]), &opts).unwrap_err(),
            GeometryError::TooFewPoints { needed: 1, got: 0 }
        );
        assert!(matches!(
            ransac(&Lines(vec![[0.0, 1.0]]), &opts),
            Err(GeometryError::Degenerate)
        ));
        let nan = RansacOptions {
            threshold_rad: f64::NAN,
            ..opts
        };
        assert_eq!(
            ransac(&problem, &nan).unwrap_err(),
            GeometryError::NonFinite
        );
    }

    #[test]
    fn adaptive_count() {
        assert_eq!(adaptive_iterations(1.0, 7, 0.99, 500), 1);
        assert_eq!(adaptive_iterations(0.0, 7, 0.99, 500), 500);
        // w = 0.8, s = 3: ln(0.01) / ln(1 - 0.512) = 6.4 -> 7.
        assert_eq!(adaptive_iterations(0.8, 3, 0.99, 500), 7);
    }
}
