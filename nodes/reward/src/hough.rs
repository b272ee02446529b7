//! Standard Hough line transform with OpenCV's conventions (`cv::HoughLines`): lines
//! x cos(theta) + y sin(theta) = rho in pixel-index coordinates (x the column, y the
//! row, pixel centres on integers), theta in [0, pi) in steps of `theta_step`, rho
//! quantised to `rho_step` and rounded half to even, accumulator peaks that beat
//! their four neighbours (strictly on the lower side) and exceed the threshold,
//! strongest first.
//!
//! Unlike OpenCV, which runs every angle for one pixel before the next and so touches
//! the whole accumulator for each pixel, votes are cast one angle at a time for all
//! pixels: that angle's accumulator row (a few KiB) stays in L1, and the rho indices
//! of a block of pixels are computed as one vector operation.

use crate::canny::Edges;
use auv_msgs::dispatched;
use std::f64::consts::PI;

/// A detected line and the number of edge pixels that voted for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Signed distance of the line from pixel (0, 0), px.
    pub rho: f64,
    /// Angle of the line's normal from the x axis, in [0, pi), rad.
    pub theta: f64,
    pub votes: u32,
}

/// Parameters of the transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoughParams {
    /// rho resolution, px.
    pub rho_step: f64,
    /// theta resolution, rad.
    pub theta_step: f64,
    /// A line needs more than this many votes.
    pub threshold: u32,
    /// At most this many lines, strongest first.
    pub max_lines: usize,
}

/// 1.5 x 2^23: adding it to an f32 of magnitude below 2^22 leaves the integer nearest
/// to it (ties to even, the default rounding) in the low mantissa bits, with plain
/// vector adds on any x86-64.
const ROUND_MAGIC: f32 = 12_582_912.0;

/// Pixels whose rho indices are computed together.
const BLOCK: usize = 256;

/// A transform for one image size: tables and accumulator reused frame to frame.
#[derive(Debug, Clone)]
pub struct Hough {
    params: HoughParams,
    width: usize,
    height: usize,
    numangle: usize,
    numrho: usize,
    /// cos and sin of each angle, divided by rho_step.
    cos: Vec<f32>,
    sin: Vec<f32>,
    /// (numangle + 2) x (numrho + 2) votes, with a zero frame for the peak test.
    /// u16 halves the memory swept per frame; a cell saturates at 65535 votes, which
    /// takes a line of 65535 edge pixels.
    accum: Vec<u16>,
    peaks: Vec<(u32, u32)>,
    xf: Vec<f32>,
    yf: Vec<f32>,
}

impl Hough {
    /// Tables for `width` x `height` images. Panics on a non-positive step (the
    /// extractor's parameters are validated before).
    pub fn new(params: HoughParams, width: usize, height: usize) -> Hough {
        assert!(params.rho_step > 0.0 && params.theta_step > 0.0);
        let step = params.theta_step;
        // OpenCV's computeNumangle for [0, pi).
        let mut numangle = (PI / step).floor() as usize + 1;
        if numangle > 1 && (PI - (numangle - 1) as f64 * step).abs() < step / 2.0 {
            numangle -= 1;
        }
        let numrho = (((width + height) * 2 + 1) as f64 / params.rho_step).round() as usize;
        // Tables as OpenCV's createTrigTable builds them: the angle accumulates in
        // f32, its sine and cosine are taken in f64 and scaled by 1/rho in f32, so
        // every vote lands in the same rho bin as OpenCV's.
        let irho = 1.0 / params.rho_step as f32;
        let (mut cos, mut sin) = (Vec::with_capacity(numangle), Vec::with_capacity(numangle));
        let mut angle = 0.0f32;
        for _ in 0..numangle {
            cos.push((f64::from(angle).cos() * f64::from(irho)) as f32);
            sin.push((f64::from(angle).sin() * f64::from(irho)) as f32);
            angle += step as f32;
        }
        Hough {
            params,
            width,
            height,
            numangle,
            numrho,
            cos,
            sin,
            accum: vec![0; (numangle + 2) * (numrho + 2)],
            peaks: Vec::new(),
            xf: Vec::new(),
            yf: Vec::new(),
        }
    }

    /// The image size these tables are for, px.
    pub fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }

    pub fn params(&self) -> &HoughParams {
        &self.params
    }

    /// Votes with `edges` (of this transform's image size) and writes the lines found
    /// into `lines`, strongest first (ties: smaller theta, then smaller rho).
    pub fn lines(&mut self, edges: &Edges, lines: &mut Vec<Line>) {
        assert_eq!(
            (edges.width, edges.height),
            (self.width, self.height),
            "edge map size"
        );
        self.accum.fill(0);
        self.xf.clear();
        self.xf.extend(edges.xs.iter().map(|&x| x as f32));
        self.yf.clear();
        self.yf.extend(edges.ys.iter().map(|&y| y as f32));
        vote(
            &mut self.accum,
            self.numrho,
            &self.cos,
            &self.sin,
            &self.xf,
            &self.yf,
        );
        self.find_peaks();
        lines.clear();
        // rho 0 at index (numrho - 1) / 2, integer division as OpenCV 4.13+.
        let (rstride, half) = (self.numrho + 2, ((self.numrho - 1) / 2) as f64);
        for &(votes, index) in self.peaks.iter().take(self.params.max_lines) {
            let (n, r) = (index as usize / rstride - 1, index as usize % rstride - 1);
            lines.push(Line {
                rho: (r as f64 - half) * self.params.rho_step,
                theta: n as f64 * self.params.theta_step,
                votes,
            });
        }
    }

    fn find_peaks(&mut self) {
        self.peaks.clear();
        let threshold = self.params.threshold.min(u32::from(u16::MAX)) as u16;
        let rstride = self.numrho + 2;
        let a = &self.accum;
        const CHUNK: usize = 32;
        for n in 1..=self.numangle {
            let row = n * rstride;
            // Almost every cell is below the threshold: test 32 at a time with a
            // vector max before looking at any one.
            for start in (1..=self.numrho).step_by(CHUNK) {
                let end = (start + CHUNK).min(self.numrho + 1);
                let max = a[row + start..row + end].iter().fold(0, |m, &v| m.max(v));
                if max <= threshold {
                    continue;
                }
                for i in row + start..row + end {
                    let v = a[i];
                    if v > threshold
                        && v > a[i - 1]
                        && v >= a[i + 1]
                        && v > a[i - rstride]
                        && v >= a[i + rstride]
                    {
                        self.peaks.push((u32::from(v), i as u32));
                    }
                }
            }
        }
        // Strongest first; equal votes in accumulator order (theta, then rho).
        self.peaks
            .sort_unstable_by(|p, q| q.0.cmp(&p.0).then(p.1.cmp(&q.1)));
    }
}

dispatched! {
    fn vote(accum: &mut [u16], numrho: usize, cos: &[f32], sin: &[f32], xs: &[f32], ys: &[f32])
        => vote_impl
}

/// Casts the votes of pixels (`xs`, `ys`) into `accum`, one angle row at a time.
#[inline(always)]
fn vote_impl(accum: &mut [u16], numrho: usize, cos: &[f32], sin: &[f32], xs: &[f32], ys: &[f32]) {
    let rstride = numrho + 2;
    // +1 for the frame column; (numrho - 1) / 2 centres rho 0, as OpenCV.
    let offset = ((numrho - 1) / 2 + 1) as i32;
    let mut index = [0i32; BLOCK];
    for (n, (&c, &s)) in cos.iter().zip(sin).enumerate() {
        let row = &mut accum[(n + 1) * rstride..(n + 2) * rstride];
        for (xs, ys) in xs.chunks(BLOCK).zip(ys.chunks(BLOCK)) {
            let index = &mut index[..xs.len()];
            for ((i, &x), &y) in index.iter_mut().zip(xs).zip(ys) {
                let v = x * c + y * s + ROUND_MAGIC;
                *i = (v.to_bits() as i32 - ROUND_MAGIC.to_bits() as i32) + offset;
            }
            for &i in index.iter() {
                let cell = &mut row[i as usize];
                *cell = cell.saturating_add(1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(threshold: u32) -> HoughParams {
        HoughParams {
            rho_step: 1.0,
            theta_step: PI / 180.0,
            threshold,
            max_lines: 10,
        }
    }

    fn edges_of(w: usize, h: usize, points: impl Iterator<Item = (i32, i32)>) -> Edges {
        let (xs, ys) = points.unzip();
        Edges {
            width: w,
            height: h,
            xs,
            ys,
        }
    }

    #[test]
    fn finds_a_vertical_and_a_horizontal_line() {
        let (w, h) = (64, 48);
        let vertical = (0..h as i32).map(|y| (20, y));
        let horizontal = (0..w as i32).map(|x| (x, 30));
        let edges = edges_of(w, h, vertical.chain(horizontal));
        let mut hough = Hough::new(params(40), w, h);
        assert_eq!(hough.numangle, 180);
        assert_eq!(hough.numrho, 225);
        let mut lines = Vec::new();
        hough.lines(&edges, &mut lines);
        assert_eq!(lines.len(), 2, "{lines:?}");
        // Pixel (20, 30) is on both lines and votes for each.
        assert_eq!(
            (lines[0].rho, lines[0].theta, lines[0].votes),
            (30.0, PI / 2.0, 65)
        );
        assert_eq!(
            (lines[1].rho, lines[1].theta, lines[1].votes),
            (20.0, 0.0, 49)
        );
    }

    #[test]
    fn a_diagonal_line_and_negative_rho() {
        // y = x - 10: normal at 135 deg, rho = (y - x) / sqrt(2) ~ -7.07.
        let (w, h) = (80, 80);
        let edges = edges_of(w, h, (10..70).map(|x| (x, x - 10)));
        let mut hough = Hough::new(params(50), w, h);
        let mut lines = Vec::new();
        hough.lines(&edges, &mut lines);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!((lines[0].theta - 0.75 * PI).abs() < 1e-9, "{lines:?}");
        assert_eq!(lines[0].rho, -7.0);
        assert_eq!(lines[0].votes, 60);
    }

    #[test]
    fn rounding_matches_round_half_even() {
        for v in [0.5f32, 1.5, 2.5, -0.5, -1.5, 3.49, -3.51, 1000.5, 4000.25] {
            let got = (v + ROUND_MAGIC).to_bits() as i32 - ROUND_MAGIC.to_bits() as i32;
            assert_eq!(got, v.round_ties_even() as i32, "{v}");
        }
    }
}
