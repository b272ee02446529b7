//! An RGB raster with the few primitives our figures need (lines, filled circles and
//! polygons, nearest-neighbour image blits, text in a built-in 3x5 pixel font) and PNG
//! output: no plotting or font dependency for a handful of charts and maps.

use std::io::BufWriter;
use std::path::Path;

pub type Rgb = [u8; 3];

pub const BLACK: Rgb = [0, 0, 0];
pub const WHITE: Rgb = [255, 255, 255];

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
        'J' => [1, 1, 1, 5, 7],
        'K' => [5, 5, 6, 5, 5],
        'L' => [4, 4, 4, 4, 7],
        'M' => [5, 7, 7, 5, 5],
        'N' => [6, 5, 5, 5, 5],
        'O' => [7, 5, 5, 5, 7],
        'P' => [7, 5, 7, 4, 4],
        'Q' => [7, 5, 5, 7, 1],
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
        ',' => [0, 0, 0, 2, 4],
        ':' => [0, 2, 0, 2, 0],
        '-' => [0, 0, 7, 0, 0],
        '+' => [0, 2, 7, 2, 0],
        '/' => [1, 1, 2, 4, 4],
        '=' => [0, 7, 0, 7, 0],
        '%' => [5, 1, 2, 4, 5],
        '(' => [1, 2, 2, 2, 1],
        ')' => [4, 2, 2, 2, 4],
        '[' => [3, 2, 2, 2, 3],
        ']' => [6, 2, 2, 2, 6],
        '#' => [5, 7, 5, 7, 5],
        '_' => [0, 0, 0, 0, 7],
        _ => [0; 5],
    }
}

/// Width of `s` in pixels at `scale`.
pub fn text_width(s: &str, scale: i64) -> i64 {
    s.chars().count() as i64 * 4 * scale
}

pub struct Canvas {
    w: usize,
    h: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    /// A white canvas of `w` x `h` px.
    pub fn new(w: usize, h: usize) -> Canvas {
        Canvas {
            w,
            h,
            rgb: vec![255; w * h * 3],
        }
    }

    pub fn width(&self) -> usize {
        self.w
    }

    pub fn height(&self) -> usize {
        self.h
    }

    /// The pixel at (x, y), if inside.
    pub fn pixel(&self, x: usize, y: usize) -> Option<Rgb> {
        (x < self.w && y < self.h).then(|| {
            let i = (y * self.w + x) * 3;
            [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
        })
    }

    /// Sets one pixel; outside the canvas is ignored.
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h {
            let i = (y as usize * self.w + x as usize) * 3;
            self.rgb[i..i + 3].copy_from_slice(&c);
        }
    }

    /// A line `width` px thick (1 or more).
    pub fn line(&mut self, (x0, y0): (f64, f64), (x1, y1): (f64, f64), width: i64, c: Rgb) {
        if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
            return;
        }
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).clamp(1, 100_000);
        let lo = -(width - 1) / 2;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t);
            for dy in lo..lo + width {
                for dx in lo..lo + width {
                    self.put(x.round() as i64 + dx, y.round() as i64 + dy, c);
                }
            }
        }
    }

    /// A filled axis-aligned rectangle from (x0, y0) to (x1, y1) inclusive.
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.max(0)..=y1.min(self.h as i64 - 1) {
            for x in x0.max(0)..=x1.min(self.w as i64 - 1) {
                self.put(x, y, c);
            }
        }
    }

    /// A filled disc.
    pub fn disc(&mut self, (cx, cy): (f64, f64), r: f64, c: Rgb) {
        if !(cx.is_finite() && cy.is_finite() && r.is_finite()) {
            return;
        }
        let r = r.clamp(0.5, 1e5);
        for y in (cy - r).floor() as i64..=(cy + r).ceil() as i64 {
            for x in (cx - r).floor() as i64..=(cx + r).ceil() as i64 {
                let (dx, dy) = (x as f64 - cx, y as f64 - cy);
                if dx * dx + dy * dy <= r * r {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// A circle outline.
    pub fn ring(&mut self, (cx, cy): (f64, f64), r: f64, c: Rgb) {
        let n = (r * 8.0).clamp(16.0, 4096.0) as usize;
        for k in 0..n {
            let (a, b) = (
                k as f64 * std::f64::consts::TAU / n as f64,
                (k + 1) as f64 * std::f64::consts::TAU / n as f64,
            );
            self.line(
                (cx + r * a.cos(), cy + r * a.sin()),
                (cx + r * b.cos(), cy + r * b.sin()),
                1,
                c,
            );
        }
    }

    /// A filled simple polygon (either winding, convex or not), even-odd rule,
    /// sampled at pixel centres.
    pub fn polygon(&mut self, points: &[(f64, f64)], c: Rgb) {
        if points.len() < 3 || points.iter().any(|p| !(p.0.is_finite() && p.1.is_finite())) {
            return;
        }
        let lo = points.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let mut xs = Vec::new();
        for y in lo.floor().max(0.0) as i64..=hi.ceil().min(self.h as f64) as i64 {
            let yc = y as f64 + 0.5;
            xs.clear();
            for (k, a) in points.iter().enumerate() {
                let b = points[(k + 1) % points.len()];
                if (a.1 <= yc) != (b.1 <= yc) {
                    xs.push(a.0 + (yc - a.1) / (b.1 - a.1) * (b.0 - a.0));
                }
            }
            xs.sort_by(f64::total_cmp);
            for pair in xs.chunks_exact(2) {
                for x in (pair[0] - 0.5).ceil() as i64..=(pair[1] - 0.5).floor() as i64 {
                    self.put(x, y, c);
                }
            }
        }
    }

    /// Copies an RGB image of `w` x `h` px scaled (nearest neighbour) into the box at
    /// (x, y) of `bw` x `bh` px.
    pub fn blit(
        &mut self,
        rgb: &[u8],
        (w, h): (usize, usize),
        (x, y): (i64, i64),
        (bw, bh): (usize, usize),
    ) {
        if w == 0 || h == 0 || rgb.len() < w * h * 3 {
            return;
        }
        for by in 0..bh {
            let sy = by * h / bh;
            for bx in 0..bw {
                let sx = bx * w / bw;
                let i = (sy * w + sx) * 3;
                self.put(
                    x + bx as i64,
                    y + by as i64,
                    [rgb[i], rgb[i + 1], rgb[i + 2]],
                );
            }
        }
    }

    /// Text at (x, y) top-left, each font pixel `scale` px wide.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        for (k, ch) in s.chars().enumerate() {
            for (row, bits) in glyph(ch).iter().enumerate() {
                for col in 0..3 {
                    if bits >> (2 - col) & 1 == 1 {
                        let px = x + (k as i64 * 4 + col) * scale;
                        let py = y + row as i64 * scale;
                        self.rect(px, py, px + scale - 1, py + scale - 1, c);
                    }
                }
            }
        }
    }

    /// Writes the canvas as an 8-bit RGB PNG.
    pub fn write_png(&self, path: &Path) -> std::io::Result<()> {
        let file = std::fs::File::create(path)?;
        let mut enc = png::Encoder::new(BufWriter::new(file), self.w as u32, self.h as u32);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(std::io::Error::other)?;
        writer
            .write_image_data(&self.rgb)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }
}

/// A number in at most about 5 characters for axis labels.
pub fn short(v: f64) -> String {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_polygon_fills_exactly_its_pixels() {
        let mut c = Canvas::new(10, 10);
        c.polygon(&[(2.0, 2.0), (6.0, 2.0), (6.0, 5.0), (2.0, 5.0)], BLACK);
        let filled = (0..10)
            .flat_map(|y| (0..10).map(move |x| (x, y)))
            .filter(|&(x, y)| c.pixel(x, y) == Some(BLACK))
            .count();
        assert_eq!(filled, 4 * 3);
        assert_eq!(c.pixel(2, 2), Some(BLACK));
        assert_eq!(c.pixel(6, 2), Some(WHITE));
    }

    #[test]
    fn a_concave_polygon_leaves_its_notch_empty() {
        let mut c = Canvas::new(20, 20);
        let u = [
            (0.0, 0.0),
            (15.0, 0.0),
            (15.0, 15.0),
            (10.0, 15.0),
            (10.0, 5.0),
            (5.0, 5.0),
            (5.0, 15.0),
            (0.0, 15.0),
        ];
        c.polygon(&u, BLACK);
        assert_eq!(c.pixel(7, 10), Some(WHITE));
        assert_eq!(c.pixel(2, 10), Some(BLACK));
        assert_eq!(c.pixel(12, 10), Some(BLACK));
    }

    #[test]
    fn drawing_outside_or_with_nan_is_ignored() {
        let mut c = Canvas::new(4, 4);
        c.line((f64::NAN, 0.0), (3.0, 3.0), 1, BLACK);
        c.disc((-100.0, -100.0), 3.0, BLACK);
        c.polygon(&[(0.0, 0.0), (f64::INFINITY, 1.0), (1.0, 2.0)], BLACK);
        assert!((0..4).all(|y| (0..4).all(|x| c.pixel(x, y) == Some(WHITE))));
    }

    #[test]
    fn blit_scales_by_nearest_neighbour() {
        let mut c = Canvas::new(4, 2);
        let src = [255, 0, 0, 0, 0, 255];
        c.blit(&src, (2, 1), (0, 0), (4, 2));
        assert_eq!(c.pixel(1, 1), Some([255, 0, 0]));
        assert_eq!(c.pixel(2, 0), Some([0, 0, 255]));
    }
}
