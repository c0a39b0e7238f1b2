//! A run's tick records handled as they come instead of kept: each one written to
//! `trajectory.csv` through a buffered writer, added to the online figures of `metrics.json`
//! ([`TickStats`]) and offered to a bounded, decimated series for the plots ([`PlotSeries`]).
//! Host memory then does not grow with the route.

use super::error::SimError;
use super::metrics::{summarise_figures, Metrics, RunSummaryInput};
use super::tick_stats::TickStats;
use super::trajectory::{write_trajectory_header, write_trajectory_line, TickRecord};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Most records a [`PlotSeries`] holds (the plots need no more points than this).
pub const PLOT_POINTS: usize = 20_000;

/// Every k-th record of a run, k doubling whenever the series would grow past its bound, so it
/// holds between half its bound and its bound of records evenly spread over the whole run (the
/// first and, once finished, the last record included).
#[derive(Clone, Debug)]
pub struct PlotSeries {
    max_points: usize,
    stride: usize,
    seen: usize,
    points: Vec<TickRecord>,
    last: Option<TickRecord>,
}

impl PlotSeries {
    /// An empty series of at most `max_points` records (at least 2).
    pub fn new(max_points: usize) -> Self {
        Self {
            max_points: max_points.max(2),
            stride: 1,
            seen: 0,
            points: Vec::new(),
            last: None,
        }
    }

    /// The series of a whole list of records.
    pub fn of(records: &[TickRecord], max_points: usize) -> Vec<TickRecord> {
        let mut series = Self::new(max_points);
        for r in records {
            series.push(r);
        }
        series.finish()
    }

    /// The next record.
    pub fn push(&mut self, r: &TickRecord) {
        if self.seen.is_multiple_of(self.stride) {
            if self.points.len() + 1 >= self.max_points {
                // Keep every other point: the stride doubles and the kept indices stay on it.
                let mut k = 0;
                self.points.retain(|_| {
                    k += 1;
                    (k - 1usize).is_multiple_of(2)
                });
                self.stride *= 2;
            }
            if self.seen.is_multiple_of(self.stride) {
                self.points.push(*r);
            }
        }
        self.last = Some(*r);
        self.seen += 1;
    }

    /// The kept records, the run's last record at the end.
    pub fn finish(mut self) -> Vec<TickRecord> {
        let last_kept = self.seen.saturating_sub(1).is_multiple_of(self.stride);
        if let (Some(last), false) = (self.last, last_kept) {
            self.points.push(last);
        }
        self.points
    }
}

/// `trajectory.csv` written line by line as the run goes.
pub struct TrajectoryWriter {
    path: PathBuf,
    out: BufWriter<std::fs::File>,
    error: Option<std::io::Error>,
}

impl TrajectoryWriter {
    /// Creates `path` and writes the header.
    pub fn create(path: &Path) -> Result<Self, SimError> {
        let io = |source| SimError::Io {
            path: path.display().to_string(),
            source,
        };
        let file = std::fs::File::create(path).map_err(io)?;
        let mut out = BufWriter::with_capacity(1 << 16, file);
        write_trajectory_header(&mut out).map_err(io)?;
        Ok(Self {
            path: path.to_path_buf(),
            out,
            error: None,
        })
    }

    /// Writes one line; the first error is kept for [`TrajectoryWriter::finish`] and the lines
    /// after it are dropped.
    pub fn write(&mut self, r: &TickRecord) {
        if self.error.is_none() {
            if let Err(e) = write_trajectory_line(&mut self.out, r) {
                self.error = Some(e);
            }
        }
    }

    /// Flushes the file; the first error of the run, if any, names it.
    pub fn finish(mut self) -> Result<PathBuf, SimError> {
        let result = match self.error.take() {
            Some(e) => Err(e),
            None => self.out.flush(),
        };
        result.map_err(|source| SimError::Io {
            path: self.path.display().to_string(),
            source,
        })?;
        Ok(self.path)
    }
}

/// Where the records of a streamed run go.
pub struct RecordStream {
    /// The online figures of `metrics.json`.
    pub stats: TickStats,
    /// The plots' series.
    pub plot: PlotSeries,
    /// `trajectory.csv`, when written.
    pub trajectory: Option<TrajectoryWriter>,
}

/// What a finished stream gives the run's output.
pub struct StreamedOutput {
    /// The summary, from the online figures.
    pub metrics: Metrics,
    /// The plots' series.
    pub plot_series: Vec<TickRecord>,
    /// `trajectory.csv` once flushed, or why writing it failed; `None` when not written.
    pub trajectory: Option<Result<PathBuf, String>>,
}

impl RecordStream {
    /// A stream of a run with ticks of `tick_period_s`, the `[metrics]` switch window and
    /// settled key, writing `trajectory.csv` to `trajectory` when given.
    pub fn new(
        tick_period_s: f64,
        switch_window_s: f64,
        settled_from_key: u16,
        trajectory: Option<TrajectoryWriter>,
    ) -> Self {
        Self {
            stats: TickStats::new(tick_period_s, switch_window_s, settled_from_key),
            plot: PlotSeries::new(PLOT_POINTS),
            trajectory,
        }
    }

    /// The end of the run: the summary with `info`, the plots' series, `trajectory.csv` flushed.
    pub fn finish(self, info: &RunSummaryInput) -> StreamedOutput {
        StreamedOutput {
            metrics: summarise_figures(self.stats.finish(), info),
            plot_series: self.plot.finish(),
            trajectory: self
                .trajectory
                .map(|t| t.finish().map_err(|e| e.to_string())),
        }
    }

    /// One record; `switch` when the controller switched segment on it.
    pub fn push(&mut self, r: &TickRecord, switch: bool) {
        self.stats.push(r, switch);
        self.plot.push(r);
        if let Some(t) = self.trajectory.as_mut() {
            t.write(r);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::pose::Pose;

    fn rec(k: usize) -> TickRecord {
        TickRecord {
            t_s: k as f64 * 0.01,
            pose: Pose::default(),
            s_m: 0.0,
            position_error_m: 0.0,
            lateral_error_m: 0.0,
            angular_error_rad: 0.0,
            image_error_px: 0.0,
            v_mps: 0.0,
            omega_radps: 0.0,
            v_law_mps: 0.0,
            omega_law_radps: 0.0,
            omega_t_radps: 0.0,
            m: 0.0,
            m_d: 0.0,
            target_index: 1,
            measurement_timeout: false,
            measurement_lost: false,
        }
    }

    #[test]
    fn the_plot_series_stays_bounded_and_evenly_spread_over_the_run() {
        for n in [1usize, 5, 99, 100, 101, 1_000, 12_345] {
            let records: Vec<TickRecord> = (0..n).map(rec).collect();
            let kept = PlotSeries::of(&records, 100);
            assert!(kept.len() <= 101, "{n}: {}", kept.len());
            assert!(n < 100 || kept.len() >= 50, "{n}: {}", kept.len());
            assert_eq!(kept.first().map(|r| r.t_s), Some(0.0));
            assert_eq!(kept.last().map(|r| r.t_s), records.last().map(|r| r.t_s));
            // Even spacing: every gap but the last one is the same stride.
            let ticks: Vec<usize> = kept
                .iter()
                .map(|r| (r.t_s * 100.0).round() as usize)
                .collect();
            let gaps: Vec<usize> = ticks.windows(2).map(|w| w[1] - w[0]).collect();
            if gaps.len() > 2 {
                let stride = gaps[0];
                assert!(
                    gaps[..gaps.len() - 1].iter().all(|&g| g == stride),
                    "{n}: {gaps:?}"
                );
            }
        }
        // Short runs are kept whole.
        assert_eq!(
            PlotSeries::of(&(0..60).map(rec).collect::<Vec<_>>(), 100).len(),
            60
        );
    }
}
