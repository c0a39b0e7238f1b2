//! `switches.svg`: m(0) and m_ki of each segment a switch started, the along-path error at each
//! switch against the key image left, marked by the switch's cause, and the heading error at each
//! switch (an alternation of its sign from one switch to the next is the oscillation of
//! method.md §7.15).

use super::error::SimError;
use super::plots::{draw_legend, framed_chart, plot_err, range, Frame};
use super::recorder::SwitchEvent;
use plotters::prelude::*;
use vpf_firmware::SwitchCause;

/// File name of the switch plot in a run's directory.
pub const SWITCH_PLOT: &str = "switches.svg";

/// Marker size [px].
const MARKER_PX: i32 = 4;

/// How the switches of one cause are drawn.
struct CauseStyle {
    cause: Option<SwitchCause>,
    label: &'static str,
    color: RGBColor,
}

const CAUSE_STYLES: [CauseStyle; 5] = [
    CauseStyle {
        cause: Some(SwitchCause::ImageError),
        label: "image error",
        color: BLUE,
    },
    CauseStyle {
        cause: Some(SwitchCause::Timeout),
        label: "timeout",
        color: RED,
    },
    CauseStyle {
        cause: Some(SwitchCause::KeyCrossing),
        label: "key crossing",
        color: GREEN,
    },
    CauseStyle {
        cause: Some(SwitchCause::RouteEnd),
        label: "route end",
        color: BLACK,
    },
    CauseStyle {
        cause: None,
        label: "cause not told",
        color: RGBColor(128, 128, 128),
    },
];

/// The marker of a switch of `cause` at `at`: a disc for the image error, a circle for the key
/// crossing, a triangle for the timeout, a cross for the route end and an untold cause.
fn marker<DB: DrawingBackend, C: Clone + 'static>(
    cause: Option<SwitchCause>,
    at: C,
    color: RGBColor,
) -> DynElement<'static, DB, C> {
    match cause {
        Some(SwitchCause::ImageError) => Circle::new(at, MARKER_PX, color.filled()).into_dyn(),
        Some(SwitchCause::KeyCrossing) => {
            Circle::new(at, MARKER_PX, color.stroke_width(2)).into_dyn()
        }
        Some(SwitchCause::Timeout) => {
            TriangleMarker::new(at, MARKER_PX + 1, color.filled()).into_dyn()
        }
        Some(SwitchCause::RouteEnd) | None => {
            Cross::new(at, MARKER_PX + 1, color.stroke_width(2)).into_dyn()
        }
    }
}

/// Writes the switch plot of `switches` to `file`.
pub fn plot_switches(file: &std::path::Path, switches: &[SwitchEvent]) -> Result<(), SimError> {
    let root = SVGBackend::new(file, (900, 900)).into_drawing_area();
    root.fill(&WHITE).map_err(plot_err)?;
    let areas = root.split_evenly((3, 1));
    let frame = || Frame {
        margin_px: 8,
        y_label_area_px: 60,
    };
    let key = |e: &SwitchEvent| f64::from(e.key_index);
    let (x0, x1) = range(switches.iter().map(key).chain([0.0, 1.0]));

    // m(0) and m_ki of the segment each switch starts (it ends at the next key image).
    let next = |e: &SwitchEvent| key(e) + 1.0;
    let (y0, y1) = range(switches.iter().flat_map(|e| [e.m0, e.m_ki]));
    let mut chart = framed_chart(
        &areas[0],
        "m(0) of each segment (first measurement held) and its m_ki",
        frame(),
        (x0..x1 + 1.0, y0..y1),
        ("key image the segment ends at", "m [-]"),
    )?;
    let finite = |(x, y): &(f64, f64)| x.is_finite() && y.is_finite();
    let m_ki: Vec<(f64, f64)> = switches.iter().map(|e| (next(e), e.m_ki)).collect();
    chart
        .draw_series(LineSeries::new(
            m_ki.into_iter().filter(finite),
            BLACK.stroke_width(1),
        ))
        .map_err(plot_err)?
        .label("m_ki")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLACK));
    let m0: Vec<(f64, f64)> = switches.iter().map(|e| (next(e), e.m0)).collect();
    chart
        .draw_series(
            m0.into_iter()
                .filter(finite)
                .map(|p| Circle::new(p, MARKER_PX, MAGENTA.filled())),
        )
        .map_err(plot_err)?
        .label("m(0)")
        .legend(|(x, y)| Circle::new((x + 8, y), MARKER_PX, MAGENTA.filled()));
    draw_legend(&mut chart)?;

    // Along-path error at each switch, one marker per cause.
    let (y0, y1) = range(switches.iter().map(|e| e.along_path_error_m).chain([0.0]));
    let mut chart = framed_chart(
        &areas[1],
        "along-path error at each switch (robot minus key arc length; < 0 early)",
        frame(),
        (x0..x1 + 1.0, y0..y1),
        ("key image left", "along-path error [m]"),
    )?;
    chart
        .draw_series(LineSeries::new(
            [(x0, 0.0), (x1 + 1.0, 0.0)],
            BLACK.mix(0.3).stroke_width(1),
        ))
        .map_err(plot_err)?;
    for style in &CAUSE_STYLES {
        let points: Vec<(f64, f64)> = switches
            .iter()
            .filter(|e| e.cause == style.cause)
            .map(|e| (key(e), e.along_path_error_m))
            .filter(finite)
            .collect();
        if points.is_empty() {
            continue;
        }
        let (cause, color) = (style.cause, style.color);
        chart
            .draw_series(points.into_iter().map(|p| marker(cause, p, color)))
            .map_err(plot_err)?
            .label(style.label)
            .legend(move |(x, y)| marker(cause, (x + 8, y), color));
    }
    draw_legend(&mut chart)?;

    // Heading error at each switch, joined from one switch to the next.
    let heading: Vec<(f64, f64)> = switches
        .iter()
        .filter(|e| e.cause != Some(SwitchCause::RouteEnd))
        .map(|e| (key(e), e.heading_error_rad))
        .filter(finite)
        .collect();
    let (y0, y1) = range(heading.iter().map(|p| p.1).chain([0.0]));
    let mut chart = framed_chart(
        &areas[2],
        "heading error at each switch (robot minus path tangent)",
        frame(),
        (x0..x1 + 1.0, y0..y1),
        ("key image left", "heading error [rad]"),
    )?;
    chart
        .draw_series(LineSeries::new(
            heading.iter().copied(),
            BLUE.mix(0.6).stroke_width(1),
        ))
        .map_err(plot_err)?
        .label("heading error")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], BLUE));
    draw_legend(&mut chart)?;
    root.present().map_err(plot_err)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_switch_plot_marks_each_cause() {
        let dir = std::env::temp_dir().join(format!("vpf-switch-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let event = |key_index: u16, cause, along_m| SwitchEvent {
            t_s: f64::from(key_index),
            key_index,
            key_s_m: 1.5 * f64::from(key_index),
            robot_s_m: 1.5 * f64::from(key_index) + along_m,
            distance_m: along_m,
            cause,
            along_path_error_m: along_m,
            lateral_error_m: 0.0,
            heading_error_rad: 0.0,
            m0: 0.02 * f64::from(key_index),
            m_ki: 0.0,
        };
        let switches = [
            event(1, Some(SwitchCause::ImageError), -0.2),
            event(2, Some(SwitchCause::Timeout), 0.1),
            event(3, Some(SwitchCause::RouteEnd), 0.05),
        ];
        let file = dir.join(SWITCH_PLOT);
        plot_switches(&file, &switches).unwrap();
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(text.starts_with("<svg"));
        for label in [
            "image error",
            "timeout",
            "route end",
            "m(0)",
            "m_ki",
            "heading error",
        ] {
            assert!(text.contains(label), "{label} missing");
        }
        assert!(!text.contains("cause not told"), "no untold switch here");
        plot_switches(&dir.join("empty.svg"), &[]).unwrap();
        std::fs::remove_dir_all(&dir).ok();
    }
}
