//! The Fig. 1 style figure: |e_i - e_j| of every pair over time, one panel
//! per controller (tracking-only on top, synchronised below, same y range),
//! rendered by plotters' SVG backend into a `String`.
//!
//! Fonts: with plotters' `ttf`/`ab_glyph` features off (our feature set is
//! `svg_backend` + `line_series`), text layout uses plotters' built-in size
//! estimate and the SVG backend emits plain `<text>` elements, so no system
//! font or font file is needed; the viewer renders the text.

use plotters::prelude::*;

use super::sink::Trajectory;
use super::SimulateError;

const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

fn plot_err<E: std::fmt::Debug>(e: E) -> SimulateError {
    SimulateError::Plot {
        message: format!("{e:?}"),
    }
}

/// Renders the synchronisation error |e_i - e_j| (rad/s) of each pair over
/// time, one panel per trajectory (normally the tracking-only and the
/// synchronised run from a [`super::MemorySink`]), `width` x `height` pixels.
pub fn plot_svg(
    runs: &[&Trajectory],
    title: &str,
    width: u32,
    height: u32,
) -> Result<String, SimulateError> {
    if runs.is_empty() || runs.iter().any(|r| r.t.len() < 2) {
        return Err(SimulateError::Plot {
            message: "expected at least one trajectory with two samples, found fewer".to_string(),
        });
    }
    let t_max = runs
        .iter()
        .filter_map(|r| r.t.last().copied())
        .fold(0.0f64, f64::max);
    let t_min = runs
        .iter()
        .filter_map(|r| r.t.first().copied())
        .fold(f64::INFINITY, f64::min);
    let y_max = runs
        .iter()
        .flat_map(|r| r.sync_error.iter().flatten())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let y_max = if y_max > 0.0 { y_max * 1.05 } else { 1.0 };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(plot_err)?;
        let panels = root.split_evenly((runs.len(), 1));
        for (run, area) in runs.iter().zip(panels.iter()) {
            let caption = match run.controller {
                super::Controller::TrackingOnly => "tracking controller only (Ks = 0)",
                super::Controller::Synchronised => "with synchronising controller (eq. 11)",
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 16))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(t_min..t_max, 0.0..y_max)
                .map_err(plot_err)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc("|e_i - e_j| (rad/s)")
                .draw()
                .map_err(plot_err)?;
            for (p, label) in run.pair_labels.iter().enumerate() {
                let colour = COLOURS[p % COLOURS.len()];
                let pts = run.t.iter().zip(&run.sync_error[p]).map(|(&t, &v)| (t, v));
                chart
                    .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                    .map_err(plot_err)?
                    .label(label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(svg)
}
