//! SVG plots of a run, like the paper's figures 11-18: taught vs replayed path with the key
//! images; position, angular and image error vs time; omega and v vs time; m vs m_d; and the
//! noise sweep of figure 21.

use super::error::SimError;
use super::metrics::TickRecord;
use super::path::Path;
use super::pose::Pose;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;

/// One named curve.
pub struct Series<'a> {
    /// Legend text.
    pub name: &'a str,
    /// Points (x, y); non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
}

pub(super) fn plot_err<E: std::fmt::Debug>(e: E) -> SimError {
    SimError::Plot {
        problem: format!("{e:?}"),
    }
}

/// Range of finite values with a margin; a flat range is widened.
pub(super) fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-6);
    (lo - pad, hi + pad)
}

/// A chart of f64 x and y on an SVG drawing area.
pub(super) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The spacing around a chart.
pub(super) struct Frame {
    /// Margin around the chart [px].
    pub margin_px: u32,
    /// Width of the y label area [px].
    pub y_label_area_px: u32,
}

/// A chart on `area` with its caption, axis ranges and the mesh with the axis labels drawn.
pub(super) fn framed_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    caption: &str,
    frame: Frame,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_label, y_label): (&str, &str),
) -> Result<Chart<'a, 'b>, SimError> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 18))
        .margin(frame.margin_px)
        .x_label_area_size(32)
        .y_label_area_size(frame.y_label_area_px)
        .build_cartesian_2d(x, y)
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// Draws the legend of the labelled series of `chart`.
pub(super) fn draw_legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>) -> Result<(), SimError> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

/// Draws line series in one panel.
fn panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    caption: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series<'_>],
) -> Result<(), SimError> {
    let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = framed_chart(
        area,
        caption,
        Frame {
            margin_px: 8,
            y_label_area_px: 60,
        },
        (x0..x1, y0..y1),
        (x_label, y_label),
    )?;
    for s in series {
        let color = s.color;
        chart
            .draw_series(LineSeries::new(
                s.points
                    .iter()
                    .copied()
                    .filter(|p| p.0.is_finite() && p.1.is_finite()),
                color.stroke_width(1),
            ))
            .map_err(plot_err)?
            .label(s.name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], color));
    }
    if series.len() > 1 {
        draw_legend(&mut chart)?;
    }
    Ok(())
}

/// Stacked panels in one SVG file, `height_px` each.
fn stacked(
    file: &std::path::Path,
    panels: &[(&str, &str, &str, Vec<Series<'_>>)],
) -> Result<(), SimError> {
    let h = 300 * panels.len() as u32;
    let root = SVGBackend::new(file, (900, h)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let areas = root.split_evenly((panels.len(), 1));
    for (area, (cap, xl, yl, s)) in areas.iter().zip(panels) {
        panel(area, cap, xl, yl, s)?;
    }
    root.present().map_err(plot_err)
}

/// Taught path, replayed path and key images (figures 11, 15, 18).
pub fn plot_paths(
    file: &std::path::Path,
    title: &str,
    path: &Path,
    keys: &[Pose],
    records: &[TickRecord],
) -> Result<(), SimError> {
    let taught: Vec<(f64, f64)> = path.samples().iter().map(|p| (p.x_m, p.y_m)).collect();
    let replayed: Vec<(f64, f64)> = records.iter().map(|r| (r.pose.x_m, r.pose.y_m)).collect();
    let (x0, x1) = range(taught.iter().chain(&replayed).map(|p| p.0));
    let (y0, y1) = range(taught.iter().chain(&replayed).map(|p| p.1));
    // Equal scales on both axes.
    let (w, h) = (x1 - x0, y1 - y0);
    let px_w = 1000u32;
    let px_h = ((f64::from(px_w) * h / w).round() as u32).clamp(300, 1200) + 60;
    let root = SVGBackend::new(file, (px_w, px_h)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let mut chart = framed_chart(
        &root,
        title,
        Frame {
            margin_px: 10,
            y_label_area_px: 50,
        },
        (x0..x1, y0..y1),
        ("x [m]", "y [m]"),
    )?;
    chart
        .draw_series(LineSeries::new(taught, BLUE.stroke_width(2)))
        .map_err(plot_err)?
        .label("taught path")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE));
    chart
        .draw_series(LineSeries::new(replayed, RED.stroke_width(1)))
        .map_err(plot_err)?
        .label("replayed")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED));
    chart
        .draw_series(
            keys.iter()
                .map(|k| Circle::new((k.x_m, k.y_m), 4, BLACK.stroke_width(1))),
        )
        .map_err(plot_err)?
        .label("key images")
        .legend(|(x, y)| Circle::new((x + 8, y), 4, BLACK));
    draw_legend(&mut chart)?;
    root.present().map_err(plot_err)
}

/// The series `name` of one quantity of the records against time.
fn timed<'a>(
    name: &'a str,
    records: &[TickRecord],
    f: impl Fn(&TickRecord) -> f64,
    color: RGBColor,
) -> Series<'a> {
    Series {
        name,
        points: records.iter().map(|r| (r.t_s, f(r))).collect(),
        color,
    }
}

/// Position, angular and image error vs time (figures 12, 16).
pub fn plot_errors(file: &std::path::Path, records: &[TickRecord]) -> Result<(), SimError> {
    stacked(
        file,
        &[
            (
                "Position error",
                "t [s]",
                "[m]",
                vec![timed(
                    "distance to path",
                    records,
                    |r| r.position_error_m,
                    BLUE,
                )],
            ),
            (
                "Angular error",
                "t [s]",
                "[deg]",
                vec![timed(
                    "heading - tangent",
                    records,
                    |r| r.angular_error_rad.to_degrees(),
                    BLUE,
                )],
            ),
            (
                "Image error (19)",
                "t [s]",
                "[px]",
                vec![timed("image error", records, |r| r.image_error_px, BLUE)],
            ),
        ],
    )
}

/// omega and v vs time (figures 13, 17): the control law's (before the drive limits) beside the
/// wheel commands', and the RT term omega_t.
pub fn plot_velocities(file: &std::path::Path, records: &[TickRecord]) -> Result<(), SimError> {
    stacked(
        file,
        &[
            (
                "Rotational velocity",
                "t [s]",
                "[rad/s]",
                vec![
                    timed("omega (wheels)", records, |r| r.omega_radps, BLUE),
                    timed("omega of the law", records, |r| r.omega_law_radps, GREEN),
                    timed("omega_t (RT term)", records, |r| r.omega_t_radps, RED),
                ],
            ),
            (
                "Translational velocity",
                "t [s]",
                "[m/s]",
                vec![
                    timed("v (wheels)", records, |r| r.v_mps, BLUE),
                    timed("v of the law", records, |r| r.v_law_mps, GREEN),
                ],
            ),
        ],
    )
}

/// Measurement m and reference m_d vs time (figure 14).
pub fn plot_measurement(file: &std::path::Path, records: &[TickRecord]) -> Result<(), SimError> {
    stacked(
        file,
        &[(
            "Reference tracking",
            "t [s]",
            "[-]",
            vec![
                timed("m", records, |r| r.m, BLUE),
                timed("m_d (13)", records, |r| r.m_d, RED),
            ],
        )],
    )
}

/// Mean position and angular error vs pixel noise (figure 21): (noise, mean pos [m], mean ang [rad]).
pub fn plot_noise_sweep(file: &std::path::Path, rows: &[(f64, f64, f64)]) -> Result<(), SimError> {
    stacked(
        file,
        &[
            (
                "Mean position error vs image noise",
                "pixel noise sigma [px]",
                "[m]",
                vec![Series {
                    name: "mean position error",
                    points: rows.iter().map(|r| (r.0, r.1)).collect(),
                    color: BLUE,
                }],
            ),
            (
                "Mean angular error vs image noise",
                "pixel noise sigma [px]",
                "[deg]",
                vec![Series {
                    name: "mean angular error",
                    points: rows.iter().map(|r| (r.0, r.2.to_degrees())).collect(),
                    color: RED,
                }],
            ),
        ],
    )
}

/// File names written by [`plot_run`].
pub const RUN_PLOTS: [&str; 4] = [
    "path.svg",
    "errors.svg",
    "velocities.svg",
    "measurement.svg",
];

/// All plots of one run into `dir`.
pub fn plot_run(
    dir: &std::path::Path,
    title: &str,
    path: &Path,
    keys: &[Pose],
    records: &[TickRecord],
) -> Result<(), SimError> {
    plot_paths(&dir.join(RUN_PLOTS[0]), title, path, keys, records)?;
    plot_errors(&dir.join(RUN_PLOTS[1]), records)?;
    plot_velocities(&dir.join(RUN_PLOTS[2]), records)?;
    plot_measurement(&dir.join(RUN_PLOTS[3]), records)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plots_are_written_as_svg() {
        let dir = std::env::temp_dir().join(format!("vpf-plots-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = Path::paper_loop();
        let records: Vec<TickRecord> = (0..200)
            .map(|k| {
                let s = k as f64 * 0.1;
                TickRecord {
                    t_s: k as f64 * 0.05,
                    pose: path.pose_at(s).offset(0.05, 0.0, 0.0),
                    s_m: s,
                    position_error_m: 0.05,
                    lateral_error_m: 0.05,
                    angular_error_rad: 0.01,
                    image_error_px: 3.0,
                    v_mps: 0.3,
                    omega_radps: 0.1,
                    v_law_mps: 0.3,
                    omega_law_radps: 0.1,
                    omega_t_radps: 0.0,
                    m: f64::NAN,
                    m_d: 0.0,
                    target_index: 1,
                    measurement_timeout: false,
                    measurement_lost: false,
                }
            })
            .collect();
        let keys = [path.pose_at(0.0), path.pose_at(1.5)];
        plot_run(&dir, "test", &path, &keys, &records).unwrap();
        plot_noise_sweep(
            &dir.join("sweep.svg"),
            &[(0.5, 0.01, 0.01), (1.0, 0.02, 0.02)],
        )
        .unwrap();
        for f in RUN_PLOTS.iter().chain(&["sweep.svg"]) {
            let text = std::fs::read_to_string(dir.join(f)).unwrap();
            assert!(text.starts_with("<svg") && text.contains("polyline"), "{f}");
        }
        let velocities = std::fs::read_to_string(dir.join("velocities.svg")).unwrap();
        assert!(velocities.contains("omega of the law") && velocities.contains("omega (wheels)"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
