//! Line charts: one or more series against a shared x axis, with ticks, a grid and
//! units on both axes, vertical markers (events), and a legend where a panel holds
//! more than one kind of line.

use crate::output::{FONT, Figure, Rgb, words};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One line of a panel.
pub struct Series {
    /// Its name in the legend.
    pub name: String,
    pub colour: Rgb,
    /// (x, y) in data units; non-finite values are left out.
    pub points: Vec<(f64, f64)>,
}

/// A vertical line at `x` (an event), named in the legend.
#[derive(Debug, Clone, Copy)]
pub struct Marker {
    pub x: f64,
    pub name: &'static str,
    pub colour: Rgb,
}

/// A titled chart of series over markers; `y_label` names the quantity and its unit.
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub markers: Vec<Marker>,
}

/// The (min, max) of the finite `values`, if there is one.
pub fn min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |range, v| match range {
            None => Some((v, v)),
            Some((lo, hi)) => Some((v.min(lo), v.max(hi))),
        })
}

/// The finite (min, max) of the panel's y values with a twentieth of margin, widened
/// when flat.
fn y_range(panel: &Panel) -> (f64, f64) {
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    match min_max(ys) {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi - lo < 1e-9 => (lo - 0.5, lo + 0.5),
        Some((lo, hi)) => (lo - (hi - lo) / 20.0, hi + (hi - lo) / 20.0),
    }
}

/// Tick labels of an axis spanning `lo`..`hi`: as many decimals as tell ticks a
/// tenth of the span apart, thousands as k and millions as M (240000 as 240k).
pub fn tick_labels(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let big = lo.abs().max(hi.abs());
    let (scale, suffix) = match big {
        b if b >= 1e6 => (1e6, "M"),
        b if b >= 1e4 => (1e3, "k"),
        _ => (1.0, ""),
    };
    let step = (hi - lo).abs() / scale / 10.0;
    let decimals = match step > 0.0 && step.is_finite() {
        true => (-step.log10()).ceil().clamp(0.0, 8.0) as usize,
        false => 0,
    };
    move |v| {
        let x = v / scale;
        match x.abs() < 0.5 * 10f64.powi(-(decimals as i32)) {
            true => "0".to_owned(),
            false => format!("{x:.decimals$}{suffix}"),
        }
    }
}

fn colour([r, g, b]: Rgb) -> RGBColor {
    RGBColor(r, g, b)
}

/// Draws `panel` into `area` with the x axis spanning `x_range` and named `x_label`.
pub fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
    (x0, x1): (f64, f64),
    x_label: &str,
) -> Result<(), String> {
    let (lo, hi) = y_range(panel);
    let x1 = if x1 - x0 > 1e-12 { x1 } else { x0 + 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 17))
        .margin(6)
        .margin_right(16)
        .x_label_area_size(40)
        .y_label_area_size(62)
        .build_cartesian_2d(x0..x1, lo..hi)
        .map_err(words)?;
    axes(&mut chart, (x_label, (x0, x1)), (&panel.y_label, (lo, hi)))?;
    if lo < 0.0 && hi > 0.0 {
        let zero = PathElement::new(vec![(x0, 0.0), (x1, 0.0)], RGBColor(150, 150, 150));
        chart.draw_series(std::iter::once(zero)).map_err(words)?;
    }
    let mut named: Vec<&'static str> = Vec::new();
    for m in panel.markers.iter().filter(|m| (x0..=x1).contains(&m.x)) {
        let c = colour(m.colour);
        let line = PathElement::new(vec![(m.x, lo), (m.x, hi)], c.stroke_width(1));
        let drawn = chart.draw_series(std::iter::once(line)).map_err(words)?;
        if !named.contains(&m.name) {
            named.push(m.name);
            drawn
                .label(m.name)
                .legend(move |(x, y)| PathElement::new(vec![(x + 10, y - 6), (x + 10, y + 6)], c));
        }
    }
    for s in &panel.series {
        let c = colour(s.colour);
        let points = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        // One pixel wide: plotters joins wider lines with mitres, which shoot far out
        // of the chart at a reward's one-step spikes.
        chart
            .draw_series(LineSeries::new(points, c.stroke_width(1)))
            .map_err(words)?
            .label(s.name.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    if panel.series.len() + named.len() > 1 {
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

/// A chart of metres, seconds or counts on both axes.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Every figure's axes: named with their units, ticks labelled by [`tick_labels`],
/// a light grid.
pub fn axes<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    (x_label, (x0, x1)): (&str, (f64, f64)),
    (y_label, (y0, y1)): (&str, (f64, f64)),
) -> Result<(), String> {
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .x_labels(8)
        .y_labels(6)
        .x_label_formatter(&tick_labels(x0, x1))
        .y_label_formatter(&tick_labels(y0, y1))
        .label_style((FONT, 12))
        .axis_desc_style((FONT, 13))
        .bold_line_style(RGBColor(225, 225, 225))
        .light_line_style(RGBColor(244, 244, 244))
        .draw()
        .map_err(words)
}

/// Every figure's legend of the named lines and marks, at `position`.
pub fn legend<'a, DB: DrawingBackend + 'a>(
    chart: &mut Chart<'a, DB>,
    position: SeriesLabelPosition,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font((FONT, 12))
        .draw()
        .map_err(words)
}

/// A figure of panels stacked over one x axis, titled.
pub struct Stacked {
    pub title: String,
    pub x_label: String,
    pub panels: Vec<Panel>,
    pub x_range: (f64, f64),
}

/// Height of one panel of a [`Stacked`] figure, px.
const PANEL_HEIGHT: u32 = 230;

impl Figure for Stacked {
    fn size(&self) -> (u32, u32) {
        (900, 50 + PANEL_HEIGHT * self.panels.len().max(1) as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let body = root
            .titled(&self.title, (FONT, 22))
            .map_err(words)?
            .margin(4, 4, 8, 8);
        let areas = body.split_evenly((self.panels.len().max(1), 1));
        for (area, panel) in areas.iter().zip(&self.panels) {
            draw_panel(area, panel, self.x_range, &self.x_label)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::raster;

    #[test]
    fn ticks_tell_their_neighbours_apart_in_few_characters() {
        let steps = tick_labels(0.0, 240_000.0);
        assert_eq!(
            (steps(&240_000.0), steps(&40_000.0)),
            ("240k".into(), "40k".into())
        );
        let millions = tick_labels(0.0, 3e6);
        assert_eq!(millions(&1.5e6), "1.5M");
        let fine = tick_labels(-0.373, -0.370);
        assert_eq!(
            (fine(&-0.3705), fine(&-0.3710)),
            ("-0.3705".into(), "-0.3710".into())
        );
        let unit = tick_labels(-0.5, 1.0);
        assert_eq!((unit(&0.25), unit(&1e-12)), ("0.2".into(), "0".into()));
        let time = tick_labels(130.0, 222.0);
        assert_eq!(time(&150.0), "150");
    }

    #[test]
    fn a_series_is_drawn_inside_its_panel_in_its_colour_with_a_legend() {
        let red = [220, 0, 0];
        let blue = [0, 0, 220];
        let fig = Stacked {
            title: "T".into(),
            x_label: "time (s)".into(),
            panels: vec![Panel {
                title: "P".into(),
                y_label: "value (m)".into(),
                series: vec![
                    Series {
                        name: "a".into(),
                        colour: red,
                        points: vec![(0.0, 0.0), (1.0, 1.0), (2.0, f64::NAN), (3.0, 0.5)],
                    },
                    Series {
                        name: "b".into(),
                        colour: blue,
                        points: vec![(0.0, 1.0), (3.0, 0.0)],
                    },
                ],
                markers: vec![],
            }],
            x_range: (0.0, 3.0),
        };
        let r = raster(&fig).unwrap();
        let (w, h) = (r.width, r.height);
        // Lines are anti-aliased: a pixel mostly of one colour counts as it.
        let near = |p: Rgb, c: Rgb| p.iter().zip(c).all(|(a, b)| a.abs_diff(b) < 90);
        let of = |c: Rgb| -> Vec<(u32, u32)> {
            (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .filter(|&(x, y)| r.pixel(x, y).is_some_and(|p| near(p, c)))
                .collect()
        };
        let red_px = of(red);
        assert!(red_px.len() > 400, "{} red pixels", red_px.len());
        // Inside the plotting area: right of the y labels, above the x labels.
        assert!(red_px.iter().all(|&(x, y)| x > 60 && y < h - 40));
        assert!(of(blue).len() > 400, "{} blue pixels", of(blue).len());
    }
}
