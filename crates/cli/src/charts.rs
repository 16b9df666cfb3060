//! The PNG charts of `rayorder bench` (drawn with `plotters` into a
//! buffer, written with the project's atomic PNG writer): the paper's
//! Figures 3, 4 and 6, the two accuracy studies, and the reorder cost
//! against trace gain of every key and order (a labelled scatter).
//!
//! Text uses DejaVu Sans embedded from `assets/fonts` (its licence is next
//! to it), so the charts need no system font library.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use rayorder_render::output;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans (Bitstream Vera licence, `assets/fonts/DejaVuSans-LICENSE.txt`).
static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
/// The family name the charts ask for.
const FAMILY: &str = "sans-serif";
/// Chart size in pixels.
const SIZE: (u32, u32) = (1000, 600);

/// One colour per series, colour-blind safe (Okabe-Ito).
const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(230, 159, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(86, 180, 233),
    RGBColor(213, 94, 0),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// `c` blended halfway to white (the upper segments of a stacked bar).
fn lighten(c: RGBColor) -> RGBColor {
    let l = |v: u8| v + ((255 - v) as f32 * 0.55) as u8;
    RGBColor(l(c.0), l(c.1), l(c.2))
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The embedded font is a valid TrueType file; should it fail to
        // parse, plotters draws no text and the chart is still written.
        let _ = plotters::style::register_font(FAMILY, FontStyle::Normal, FONT);
    });
}

fn err(e: impl std::fmt::Display) -> anyhow::Error {
    anyhow!("drawing a chart: {e}")
}

/// Draws into an RGB buffer with `draw` and writes it as a PNG at `path`.
fn render_png(path: &Path, draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> Result<()>) -> Result<()> {
    register_font();
    let (w, h) = SIZE;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        draw(&root)?;
        root.present().map_err(err)?;
    }
    output::write_png_rgb8(path, w, h, &buf)?;
    Ok(())
}

/// A line chart: one `(label, points)` series each.
pub struct Lines<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// X axis description.
    pub x_desc: &'a str,
    /// Y axis description.
    pub y_desc: &'a str,
    /// Logarithmic x axis (base 2 ticks read as the values).
    pub log_x: bool,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The series.
    pub series: Vec<(String, Vec<(f64, f64)>)>,
}

fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (if log { 1.0 } else { 0.0 }, 1.0);
    }
    if log {
        (lo / 1.5, hi * 1.5)
    } else {
        let pad = ((hi - lo) * 0.08).max(hi.abs() * 0.05).max(1e-9);
        ((lo - pad).min(0.0), hi + pad)
    }
}

fn draw_lines(area: &DrawingArea<BitMapBackend<'_>, Shift>, spec: &Lines<'_>) -> Result<()> {
    let xs = || spec.series.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
    let ys = || spec.series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1));
    let (x0, x1) = range(xs(), spec.log_x);
    let (y0, y1) = range(ys(), spec.log_y);
    let mut builder = ChartBuilder::on(area);
    builder.caption(spec.title, (FAMILY, 19)).margin(16).x_label_area_size(48).y_label_area_size(72);
    // The four axis kinds are four chart types: one macro-free helper each.
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(spec.x_desc)
                .y_desc(spec.y_desc)
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 16))
                .draw()
                .map_err(err)?;
            for (i, (label, points)) in spec.series.iter().enumerate() {
                let c = color(i);
                chart
                    .draw_series(LineSeries::new(points.iter().copied(), c.stroke_width(2)))
                    .map_err(err)?
                    .label(label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
                chart.draw_series(points.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
            }
            chart
                .configure_series_labels()
                .label_font((FAMILY, 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }};
    }
    match (spec.log_x, spec.log_y) {
        (false, false) => finish!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?),
        (true, false) => finish!(builder.build_cartesian_2d((x0..x1).log_scale(), y0..y1).map_err(err)?),
        (false, true) => finish!(builder.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(err)?),
        (true, true) => finish!(builder.build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale()).map_err(err)?),
    }
    Ok(())
}

/// Writes a line chart.
pub fn lines(path: &Path, spec: &Lines<'_>) -> Result<()> {
    render_png(path, |root| draw_lines(root, spec))
}

/// Writes two line charts side by side.
pub fn lines_pair(path: &Path, left: &Lines<'_>, right: &Lines<'_>) -> Result<()> {
    render_png(path, |root| {
        let areas = root.split_evenly((1, 2));
        draw_lines(&areas[0], left)?;
        draw_lines(&areas[1], right)
    })
}

/// A grouped, stacked bar chart: for each group (x label) one bar per
/// series entry, each bar a stack of segments.
pub struct Bars<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// Y axis description.
    pub y_desc: &'a str,
    /// The groups along x, e.g. scenes.
    pub groups: Vec<String>,
    /// The bars of each group, e.g. orders (one name per bar).
    pub bars: Vec<String>,
    /// The stacked segments' names, e.g. `render`, `reorder`.
    pub segments: Vec<String>,
    /// `values[group][bar][segment]`.
    pub values: Vec<Vec<Vec<f64>>>,
    /// Colour by bar (`true`, segments shaded) or by segment (`false`).
    pub color_by_bar: bool,
}

/// Writes a grouped, stacked bar chart.
pub fn bars(path: &Path, spec: &Bars<'_>) -> Result<()> {
    render_png(path, |root| {
        let nb = spec.bars.len().max(1) as f64;
        let ng = spec.groups.len().max(1);
        let top = spec
            .values
            .iter()
            .flat_map(|g| g.iter().map(|b| b.iter().filter(|v| v.is_finite()).sum::<f64>()))
            .fold(0.0f64, f64::max)
            .max(1e-9)
            * 1.3; // headroom for the legend
        let mut chart = ChartBuilder::on(root)
            .caption(spec.title, (FAMILY, 19))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(0f64..ng as f64, 0f64..top)
            .map_err(err)?;
        let groups = spec.groups.clone();
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(ng * 2 + 1)
            .x_label_formatter(&|x| {
                let i = (x - 0.5).round();
                if (x - 0.5 - i).abs() < 1e-6 && i >= 0.0 {
                    groups.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .y_desc(spec.y_desc)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .draw()
            .map_err(err)?;
        let width = 0.8 / nb;
        let mut legend_done = vec![false; spec.bars.len().max(spec.segments.len())];
        for (g, group) in spec.values.iter().enumerate() {
            for (b, bar) in group.iter().enumerate() {
                let x0 = g as f64 + 0.1 + b as f64 * width;
                let mut y = 0.0;
                for (s, &v) in bar.iter().enumerate() {
                    if !v.is_finite() || v <= 0.0 {
                        continue;
                    }
                    let (key, c) = if spec.color_by_bar {
                        (b, if s == 0 { color(b) } else { lighten(color(b)) })
                    } else {
                        (s, color(s))
                    };
                    let rect = Rectangle::new([(x0, y), (x0 + width * 0.92, y + v)], c.filled());
                    let series = chart.draw_series(std::iter::once(rect)).map_err(err)?;
                    if !legend_done[key] && (!spec.color_by_bar || s == 0) {
                        legend_done[key] = true;
                        let name = if spec.color_by_bar { &spec.bars[b] } else { &spec.segments[s] };
                        series
                            .label(name.as_str())
                            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], c.filled()));
                    }
                    y += v;
                }
            }
        }
        chart
            .configure_series_labels()
            .label_font((FAMILY, 14))
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        Ok(())
    })
}

/// A labelled point of a [`Scatter`]: `(x, y, label)`.
pub type LabelledPoint = (f64, f64, String);

/// A labelled scatter chart: one series of `(x, y, label)` points each,
/// every point drawn with its label beside it, and an optional horizontal
/// reference line (e.g. "no gain" at 1.0).
pub struct Scatter<'a> {
    /// Title above the chart.
    pub title: &'a str,
    /// X axis description.
    pub x_desc: &'a str,
    /// Y axis description.
    pub y_desc: &'a str,
    /// `y` of a dashed reference line, if any.
    pub reference_y: Option<f64>,
    /// The series.
    pub series: Vec<(String, Vec<LabelledPoint>)>,
}

/// Writes a labelled scatter chart.
pub fn scatter(path: &Path, spec: &Scatter<'_>) -> Result<()> {
    render_png(path, |root| {
        let xs = || spec.series.iter().flat_map(|(_, p)| p.iter().map(|q| q.0));
        let ys = || spec.series.iter().flat_map(|(_, p)| p.iter().map(|q| q.1)).chain(spec.reference_y);
        let (x0, x1) = range(xs(), false);
        let (mut y0, mut y1) = range(ys(), false);
        // Gains sit near 1: a range from 0 would flatten them.
        if let Some(r) = spec.reference_y {
            let lo = ys().filter(|v| v.is_finite()).fold(r, f64::min);
            let hi = ys().filter(|v| v.is_finite()).fold(r, f64::max);
            let pad = ((hi - lo) * 0.12).max(0.02);
            (y0, y1) = (lo - pad, hi + pad);
        }
        let mut chart = ChartBuilder::on(root)
            .caption(spec.title, (FAMILY, 19))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1 * 1.12, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(spec.x_desc)
            .y_desc(spec.y_desc)
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 16))
            .draw()
            .map_err(err)?;
        if let Some(r) = spec.reference_y {
            let line = DashedLineSeries::new([(x0, r), (x1 * 1.12, r)], 6, 4, BLACK.mix(0.6).stroke_width(1));
            chart.draw_series(line).map_err(err)?;
        }
        for (i, (label, points)) in spec.series.iter().enumerate() {
            let c = color(i);
            let finite = || points.iter().filter(|p| p.0.is_finite() && p.1.is_finite());
            chart
                .draw_series(finite().map(|p| Circle::new((p.0, p.1), 5, c.filled())))
                .map_err(err)?
                .label(label.as_str())
                .legend(move |(x, y)| Circle::new((x + 8, y), 5, c.filled()));
            let text = (FAMILY, 12).into_font().color(&c);
            chart.draw_series(finite().map(|p| Text::new(p.2.clone(), (p.0, p.1), text.clone()))).map_err(err)?;
        }
        chart
            .configure_series_labels()
            .label_font((FAMILY, 14))
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_are_written_as_pngs() {
        let dir = tempfile::tempdir().unwrap();
        let line = dir.path().join("l.png");
        lines(
            &line,
            &Lines {
                title: "t",
                x_desc: "x",
                y_desc: "y",
                log_x: true,
                log_y: true,
                series: vec![("a".into(), vec![(1.0, 2.0), (4.0, 0.5)])],
            },
        )
        .unwrap();
        let bar = dir.path().join("b.png");
        bars(
            &bar,
            &Bars {
                title: "t",
                y_desc: "ms",
                groups: vec!["g".into()],
                bars: vec!["b0".into(), "b1".into()],
                segments: vec!["s0".into(), "s1".into()],
                values: vec![vec![vec![1.0, 2.0], vec![3.0, f64::NAN]]],
                color_by_bar: true,
            },
        )
        .unwrap();
        let dots = dir.path().join("s.png");
        scatter(
            &dots,
            &Scatter {
                title: "t",
                x_desc: "reorder ms",
                y_desc: "trace gain",
                reference_y: Some(1.0),
                series: vec![("a".into(), vec![(0.0, 1.0, "static".into()), (5.0, 1.2, "k".into())])],
            },
        )
        .unwrap();
        for p in [line, bar, dots] {
            let img = image::open(&p).unwrap();
            assert_eq!((img.width(), img.height()), SIZE);
        }
    }
}
