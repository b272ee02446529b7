//! The learning-curve PNG: mean return, success rate and episode length against
//! environment steps, one panel each, with axis ranges written in a built-in 3x5
//! pixel font (no plotting or font dependency for three line charts).

use crate::trainer::Metrics;
use std::io::BufWriter;
use std::path::Path;

/// 3x5 glyphs, one row per 3 low bits, top row first.
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        'C' => [7, 4, 4, 4, 7],
        'D' => [6, 5, 5, 5, 6],
        'E' => [7, 4, 6, 4, 7],
        'F' => [7, 4, 6, 4, 4],
        'G' => [7, 4, 5, 5, 7],
        'H' => [5, 5, 7, 5, 5],
        'I' => [7, 2, 2, 2, 7],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [7, 5, 5, 5, 7],
        'P' => [7, 5, 7, 4, 4],
        'R' => [6, 5, 6, 5, 5],
        'S' => [7, 4, 7, 1, 7],
        'T' => [7, 2, 2, 2, 2],
        'U' => [5, 5, 5, 5, 7],
        'V' => [5, 5, 5, 5, 2],
        'W' => [5, 5, 7, 7, 5],
        'X' => [5, 5, 2, 5, 5],
        'Y' => [5, 5, 2, 2, 2],
        'Z' => [7, 1, 2, 4, 7],
        '.' => [0, 0, 0, 0, 2],
        '-' => [0, 0, 7, 0, 0],
        '%' => [5, 1, 2, 4, 5],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        _ => [0; 5],
    }
}

struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(w: usize, h: usize) -> Canvas {
        Canvas {
            w,
            h,
            rgb: vec![255; w * h * 3],
        }
    }

    fn put(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), c: [u8; 3]) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            self.put(x.round() as i64, y.round() as i64, c);
            self.put(x.round() as i64, y.round() as i64 + 1, c);
        }
    }

    /// Text at (x, y) top-left, each font pixel `scale` pixels wide.
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            for (row, bits) in g.iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        for dy in 0..scale {
                            for dx in 0..scale {
                                let px = x + (k as i64 * 4 + col) * scale + dx;
                                self.put(px, y + row as i64 * scale + dy, [0, 0, 0]);
                            }
                        }
                    }
                }
            }
        }
    }
}

fn short(v: f64) -> String {
    let a = v.abs();
    if a >= 1e6 {
        format!("{:.1}M", v / 1e6)
    } else if a >= 1e3 {
        format!("{:.0}K", v / 1e3)
    } else if v == 0.0 {
        "0".into()
    } else if a >= 10.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.2}")
    }
}

/// Draws the curves of `rows` into a PNG at `path`.
pub fn learning_curve(rows: &[Metrics], title: &str, path: &Path) -> std::io::Result<()> {
    let (w, panel_h, margin) = (900usize, 220usize, 60.0);
    type Series = fn(&Metrics) -> f64;
    let panels: [(&str, Series, [u8; 3]); 3] = [
        (
            "MEAN RETURN (LAST 100 EPISODES)",
            |m| m.mean_return,
            [31, 119, 180],
        ),
        ("SUCCESS RATE", |m| m.success_rate, [44, 160, 44]),
        ("EPISODE LENGTH (STEPS)", |m| m.mean_length, [214, 39, 40]),
    ];
    let h = 40 + panel_h * panels.len() + 30;
    let mut c = Canvas::new(w, h);
    c.text(10, 10, title, 3);
    let x_max = rows.last().map_or(1.0, |m| m.env_steps as f64).max(1.0);
    for (p, (name, f, colour)) in panels.iter().enumerate() {
        let top = 40.0 + (p * panel_h) as f64 + 20.0;
        let bottom = top + panel_h as f64 - 40.0;
        let (left, right) = (margin, w as f64 - 20.0);
        let vals: Vec<f64> = rows.iter().map(f).collect();
        let mut lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
        let mut hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !lo.is_finite() {
            (lo, hi) = (0.0, 1.0);
        }
        if hi - lo < 1e-9 {
            hi = lo + 1.0;
        }
        c.text(left as i64, top as i64 - 14, name, 2);
        c.line((left, top), (left, bottom), [0, 0, 0]);
        c.line((left, bottom), (right, bottom), [0, 0, 0]);
        c.text(4, top as i64, &short(hi), 2);
        c.text(4, bottom as i64 - 10, &short(lo), 2);
        let xy = |m: &Metrics, v: f64| {
            (
                left + (right - left) * m.env_steps as f64 / x_max,
                bottom - (bottom - top) * (v - lo) / (hi - lo),
            )
        };
        for (a, b) in rows
            .iter()
            .zip(vals.iter())
            .zip(rows.iter().zip(vals.iter()).skip(1))
        {
            c.line(xy(a.0, *a.1), xy(b.0, *b.1), *colour);
        }
    }
    let axis_y = (h - 24) as i64;
    c.text(margin as i64, axis_y, "0", 2);
    c.text(w as i64 / 2 - 60, axis_y, "ENV STEPS", 2);
    c.text(w as i64 - 80, axis_y, &short(x_max), 2);
    let file = std::fs::File::create(path)?;
    let mut enc = png::Encoder::new(BufWriter::new(file), w as u32, h as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header().map_err(std::io::Error::other)?;
    writer
        .write_image_data(&c.rgb)
        .map_err(std::io::Error::other)
}
