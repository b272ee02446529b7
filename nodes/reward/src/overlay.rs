//! The debug image: the grey frame dimmed, its Canny edges in green, every Hough line
//! in blue and the centre line in red, so a person can see at a glance what the
//! reward was computed from.

use crate::extractor::Extraction;

const EDGE: [u8; 3] = [0, 255, 0];
const LINE: [u8; 3] = [60, 120, 255];
const CENTRE: [u8; 3] = [255, 0, 0];

/// Draws the overlay of `extraction` over its `grey` frame into `rgb` (rgb8,
/// resized to width * height * 3).
pub fn draw(grey: &[u8], extraction: &Extraction, rgb: &mut Vec<u8>) {
    let (w, h) = (extraction.width, extraction.height);
    assert_eq!(grey.len(), w * h, "grey frame size");
    rgb.clear();
    rgb.extend(grey.iter().flat_map(|&g| {
        let g = g / 2;
        [g, g, g]
    }));
    for (&x, &y) in extraction.edges.xs.iter().zip(&extraction.edges.ys) {
        put(rgb, w, x as usize, y as usize, EDGE);
    }
    for line in &extraction.lines {
        // Pixel-index form.
        draw_line(rgb, w, h, line.rho, line.theta, LINE);
    }
    let c = &extraction.centre;
    if c.detected {
        // Pixel-corner form to pixel-index form.
        let rho = c.rho - 0.5 * (c.theta.cos() + c.theta.sin());
        for shift in [-1.0, 0.0, 1.0] {
            draw_line(rgb, w, h, rho + shift, c.theta, CENTRE);
        }
    }
}

fn put(rgb: &mut [u8], w: usize, x: usize, y: usize, colour: [u8; 3]) {
    let i = 3 * (y * w + x);
    rgb[i..i + 3].copy_from_slice(&colour);
}

/// Draws x cos(theta) + y sin(theta) = rho (pixel indices), one pixel per step along
/// its longer image extent.
fn draw_line(rgb: &mut [u8], w: usize, h: usize, rho: f64, theta: f64, colour: [u8; 3]) {
    let (c, s) = (theta.cos(), theta.sin());
    if s.abs() > c.abs() {
        // Closer to horizontal: one pixel per column.
        for x in 0..w {
            let y = ((rho - x as f64 * c) / s).round();
            if (0.0..h as f64).contains(&y) {
                put(rgb, w, x, y as usize, colour);
            }
        }
    } else {
        for y in 0..h {
            let x = ((rho - y as f64 * s) / c).round();
            if (0.0..w as f64).contains(&x) {
                put(rgb, w, x as usize, y, colour);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::centre_line::CentreLine;
    use crate::hough::Line;

    #[test]
    fn draws_edges_lines_and_the_centre() {
        let (w, h) = (10, 8);
        let mut x = Extraction {
            width: w,
            height: h,
            ..Default::default()
        };
        x.edges.width = w;
        x.edges.height = h;
        x.edges.xs = vec![1];
        x.edges.ys = vec![1];
        x.lines = vec![Line {
            rho: 6.0,
            theta: std::f64::consts::FRAC_PI_2,
            votes: 9,
        }];
        x.centre = CentreLine {
            detected: true,
            rho: 5.5,
            theta: 0.0,
            ..Default::default()
        };
        let mut rgb = Vec::new();
        draw(&vec![100; w * h], &x, &mut rgb);
        let px = |x: usize, y: usize| {
            [
                rgb[3 * (y * w + x)],
                rgb[3 * (y * w + x) + 1],
                rgb[3 * (y * w + x) + 2],
            ]
        };
        assert_eq!(px(0, 0), [50, 50, 50]);
        assert_eq!(px(1, 1), EDGE);
        assert_eq!(px(0, 6), LINE);
        // Centre line at pixel column 5, drawn 3 px wide over the blue row.
        for col in [4, 5, 6] {
            assert_eq!(px(col, 6), CENTRE);
            assert_eq!(px(col, 0), CENTRE);
        }
        assert_eq!(px(3, 6), LINE);
    }
}
