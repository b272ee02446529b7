//! Line charts: one or more series against a shared x axis, with the value range
//! written at the axis ends and optional vertical markers (events).

use crate::canvas::{BLACK, Canvas, Rgb, short, text_width};

/// A pixel rectangle of a canvas.
#[derive(Debug, Clone, Copy)]
pub struct Area {
    pub x: i64,
    pub y: i64,
    pub w: i64,
    pub h: i64,
}

/// One line of a panel.
pub struct Series {
    pub colour: Rgb,
    /// (x, y) in data units; non-finite values are left out.
    pub points: Vec<(f64, f64)>,
}

/// A titled chart of series, and vertical marker lines at x positions.
pub struct Panel {
    pub title: String,
    pub series: Vec<Series>,
    pub markers: Vec<(f64, Rgb)>,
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

/// The finite (min, max) of the panel's y values, widened when flat.
fn y_range(panel: &Panel) -> (f64, f64) {
    let ys = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.1));
    match min_max(ys) {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi - lo < 1e-9 => (lo - 0.5, lo + 0.5),
        Some(range) => range,
    }
}

/// Axis labels of a value range, with as many decimals as tell its ends apart.
fn range_labels(lo: f64, hi: f64) -> (String, String) {
    let (a, b) = (short(hi), short(lo));
    if a != b || hi.abs().max(lo.abs()) >= 1e3 {
        return (a, b);
    }
    let decimals = (-(hi - lo).log10()).ceil().clamp(0.0, 8.0) as usize;
    (format!("{hi:.decimals$}"), format!("{lo:.decimals$}"))
}

/// Draws `panel` into `area` (title above the axes, value range at the left) with the
/// x axis spanning `x_range`.
pub fn draw_panel(c: &mut Canvas, area: Area, panel: &Panel, (x0, x1): (f64, f64)) {
    let left = (area.x + 56) as f64;
    let right = (area.x + area.w - 10) as f64;
    let top = (area.y + 18) as f64;
    let bottom = (area.y + area.h - 6) as f64;
    let (lo, hi) = y_range(panel);
    let span_x = if x1 - x0 > 1e-12 { x1 - x0 } else { 1.0 };
    let to_px = |(x, y): (f64, f64)| {
        (
            left + (right - left) * (x - x0) / span_x,
            bottom - (bottom - top) * (y - lo) / (hi - lo),
        )
    };
    c.text(left as i64, area.y, &panel.title, 2, BLACK);
    for &(x, colour) in &panel.markers {
        let px = to_px((x, lo)).0;
        if px >= left && px <= right {
            c.line((px, top), (px, bottom), 1, colour);
        }
    }
    if lo < 0.0 && hi > 0.0 {
        let zero = to_px((x0, 0.0)).1;
        c.line((left, zero), (right, zero), 1, [200, 200, 200]);
    }
    c.line((left, top), (left, bottom), 1, BLACK);
    c.line((left, bottom), (right, bottom), 1, BLACK);
    let (hi_label, lo_label) = range_labels(lo, hi);
    c.text(
        left as i64 - 6 - text_width(&hi_label, 2),
        top as i64,
        &hi_label,
        2,
        BLACK,
    );
    c.text(
        left as i64 - 6 - text_width(&lo_label, 2),
        bottom as i64 - 10,
        &lo_label,
        2,
        BLACK,
    );
    for s in &panel.series {
        let finite = s
            .points
            .iter()
            .filter(|p| p.0.is_finite() && p.1.is_finite());
        let mut last: Option<(f64, f64)> = None;
        for &p in finite {
            let q = to_px(p);
            match last {
                Some(l) => c.line(l, q, 2, s.colour),
                None => c.put(q.0 as i64, q.1 as i64, s.colour),
            }
            last = Some(q);
        }
    }
}

/// Labels an x axis drawn by [`draw_panel`] in `area`: both ends and the name.
pub fn x_axis(c: &mut Canvas, area: Area, (x0, x1): (f64, f64), name: &str) {
    let y = area.y + area.h + 4;
    let right = area.x + area.w - 10;
    c.text(area.x + 56, y, &short(x0), 2, BLACK);
    c.text(
        area.x + area.w / 2 - text_width(name, 2) / 2,
        y,
        name,
        2,
        BLACK,
    );
    let end = short(x1);
    c.text(right - text_width(&end, 2), y, &end, 2, BLACK);
}

/// A figure of `panels` stacked over one x axis, titled.
pub fn stacked(title: &str, x_name: &str, panels: &[Panel], x_range: (f64, f64)) -> Canvas {
    let (w, panel_h) = (900i64, 200i64);
    let h = 40 + panel_h * panels.len() as i64 + 30;
    let mut c = Canvas::new(w as usize, h as usize);
    c.text(10, 10, title, 3, BLACK);
    for (k, panel) in panels.iter().enumerate() {
        let area = Area {
            x: 0,
            y: 40 + k as i64 * panel_h + 10,
            w,
            h: panel_h - 20,
        };
        draw_panel(&mut c, area, panel, x_range);
    }
    let last = Area {
        x: 0,
        y: 40 + (panels.len() as i64 - 1) * panel_h + 10,
        w,
        h: panel_h - 20,
    };
    x_axis(&mut c, last, x_range, x_name);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn range_ends_are_told_apart() {
        assert_eq!(range_labels(-0.25, 50.0), ("50".into(), "-0.25".into()));
        assert_eq!(
            range_labels(-0.3712, -0.3705),
            ("-0.3705".into(), "-0.3712".into())
        );
    }

    #[test]
    fn a_series_is_drawn_inside_its_area_in_its_colour() {
        let red = [220, 0, 0];
        let panel = Panel {
            title: "T".into(),
            series: vec![Series {
                colour: red,
                points: vec![(0.0, 0.0), (1.0, 1.0), (2.0, f64::NAN), (3.0, 0.5)],
            }],
            markers: vec![],
        };
        let mut c = Canvas::new(300, 120);
        let area = Area {
            x: 0,
            y: 0,
            w: 300,
            h: 120,
        };
        draw_panel(&mut c, area, &panel, (0.0, 3.0));
        let red_px: Vec<(usize, usize)> = (0..120)
            .flat_map(|y| (0..300).map(move |x| (x, y)))
            .filter(|&(x, y)| c.pixel(x, y) == Some(red))
            .collect();
        assert!(red_px.len() > 100, "{} red pixels", red_px.len());
        assert!(
            red_px
                .iter()
                .all(|&(x, y)| (55..=291).contains(&x) && (17..=115).contains(&y))
        );
    }
}
