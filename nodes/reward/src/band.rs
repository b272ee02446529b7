//! The pipe as a verified band between two Hough lines.
//!
//! The paper's histogram takes the most common line angle for the pipe's. Where the
//! seabed has long straight edges of its own (sand ripples, above all far away where
//! perspective packs them together) they outnumber the pipe's two edges, and the
//! histogram follows the ripples. A pipe is one band: two nearly parallel edges,
//! found as edges along their length, with the inside differing from the seabed on
//! both sides in the same sense (darker than both, or brighter than both). A sand
//! ripple's crest is such a band too, but a narrow one, and two ripple edges further
//! apart hold crests and troughs alike, so their inside, averaged, matches their
//! outside.
//!
//! For every pair of lines within `max_angle` of each other, the image is walked
//! along the pair (row by row when their bisector is within 45 deg of the vertical,
//! column by column otherwise), every [`STEP_PX`] px. A row counts when both lines
//! are inside the image and an edge pixel lies within 1 px of each, the band is
//! between `min_width` and `max_width` of the image wide, and in at least one plane
//! the mean over the inside differs by `contrast` or more from the mean over a strip
//! beyond each edge (each [`SIDE`] of the band's width), with the same sign on both
//! sides. Means are over every pixel of a span (prefix sums along rows and columns), so no
//! stripe pattern aliases into a band. The pair with the longest counted length is
//! the pipe when that length is at least `min_length` of the image's shorter side;
//! its centre line is the bisector of the two edges.
//!
//! With no such pair, a pipe cut by the image's border shows one edge: the band from
//! a line to the border it leans to, up to `border_max_width` wide, is checked the
//! same way against the side beyond the line alone, and the longest one's line is
//! the centre line (as the histogram reports one edge).

use crate::centre_line::{CentreLine, bisector, heading_offset, unwrap_near};
use crate::hough::Line;
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

/// Rows (or columns) between the samples of a band, px.
pub const STEP_PX: usize = 2;

/// Edge pixels within this distance across a line count as its support, px.
const SUPPORT_PX: i64 = 1;

/// Pixels next to an edge left out of the means (the blur spreads an edge over
/// them): this fraction of the band's width, at least [`MARGIN_MIN_PX`].
const MARGIN: f64 = 0.15;
const MARGIN_MIN_PX: f64 = 2.0;

/// Width of the strip beyond each edge that the seabed's mean is taken over,
/// fraction of the band's width.
const SIDE: f64 = 0.45;

/// A line as (heading, offset from the image centre), pixel-index coordinates.
type Folded = (f64, f64);

/// What a band must be to count as the pipe.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandParams {
    /// Narrowest and widest band, fractions of the image width.
    pub min_width: f64,
    pub max_width: f64,
    /// Least difference between the inside and each side, grey levels.
    pub contrast: f64,
    /// Least counted length, fraction of the image's shorter side.
    pub min_length: f64,
    /// Largest angle between the two edges (perspective makes a pipe's edges
    /// converge), rad.
    pub max_angle: f64,
    /// With no band found, the widest band from one edge to the image's border
    /// that counts as a pipe cut by the border, fraction of the image width (0:
    /// none).
    pub border_max_width: f64,
}

/// A line with its support along rows and along columns.
#[derive(Debug, Clone, Default)]
struct Candidate {
    heading: f64,
    offset: f64,
    /// For each row (column): whether an edge pixel lies within [`SUPPORT_PX`] of
    /// the line there.
    rows: Vec<bool>,
    cols: Vec<bool>,
}

/// Prefix sums of one plane along each row (`width + 1` per row) and along each
/// column (`height + 1` rows of `width`, row-major, so they build row by row), each
/// built when a walk first needs it.
#[derive(Debug, Clone, Default)]
struct PrefixSums {
    rows: Vec<u32>,
    cols: Vec<u32>,
}

impl PrefixSums {
    fn build(&mut self, rows: bool, plane: &[u8], width: usize, height: usize) {
        if rows {
            self.rows.clear();
            self.rows.resize((width + 1) * height, 0);
            for (row, sums) in plane
                .chunks_exact(width)
                .zip(self.rows.chunks_exact_mut(width + 1))
            {
                let mut sum = 0;
                for (s, &v) in sums[1..].iter_mut().zip(row) {
                    sum += u32::from(v);
                    *s = sum;
                }
            }
        } else {
            self.cols.clear();
            self.cols.resize((height + 1) * width, 0);
            for (y, row) in plane.chunks_exact(width).enumerate() {
                let (done, next) = self.cols.split_at_mut((y + 1) * width);
                for ((n, &d), &v) in next[..width].iter_mut().zip(&done[y * width..]).zip(row) {
                    *n = d + u32::from(v);
                }
            }
        }
    }
}

/// Buffers reused frame to frame.
#[derive(Debug, Clone, Default)]
pub struct BandScratch {
    candidates: Vec<Candidate>,
    pairs: Vec<(usize, usize, usize)>,
    sums: Vec<PrefixSums>,
    /// The image border's support: everywhere.
    border: Vec<bool>,
}

/// The planes' prefix sums for `walk`, built this frame unless `built` says so.
fn prefix_sums<'a>(
    sums: &'a mut Vec<PrefixSums>,
    walk: &Walk,
    planes: &[&[u8]],
    built: &mut [bool; 2],
) -> &'a [PrefixSums] {
    sums.resize_with(planes.len(), PrefixSums::default);
    if !std::mem::replace(&mut built[usize::from(walk.rows)], true) {
        for (sums, plane) in sums.iter_mut().zip(planes) {
            sums.build(walk.rows, plane, walk.width, walk.height);
        }
    }
    &sums[..planes.len()]
}

/// The image geometry a band is walked in: `s` runs along the band (rows or
/// columns), `u` across it.
#[derive(Debug, Clone, Copy)]
struct Walk {
    width: usize,
    height: usize,
    rows: bool,
}

impl Walk {
    fn along(&self) -> usize {
        if self.rows { self.height } else { self.width }
    }

    fn across(&self) -> usize {
        if self.rows { self.width } else { self.height }
    }

    /// Where a line (heading, offset from the centre, pixel-index coordinates)
    /// crosses row (column) 0, and how far it moves across per row (column):
    /// `u(s) = u0 + s du`.
    fn line(&self, heading: f64, offset: f64) -> (f64, f64) {
        let (cx, cy) = (
            (self.width as f64 - 1.0) / 2.0,
            (self.height as f64 - 1.0) / 2.0,
        );
        if self.rows {
            let u0 = cx + (offset + heading.sin() * cy) / heading.cos();
            (u0, -heading.tan())
        } else {
            let u0 = cy + (offset + heading.cos() * cx) / heading.sin();
            (u0, -1.0 / heading.tan())
        }
    }

    /// Index of (s, u) in a row-major plane.
    fn at(&self, s: usize, u: usize) -> usize {
        if self.rows {
            s * self.width + u
        } else {
            u * self.width + s
        }
    }

    /// Mean of a plane over the pixels of row (column) `s` from `from` to `to`
    /// across (rounded to whole pixels); None when the image clips more than half
    /// of them away (a part of a strip could be a part of a pattern) or none is
    /// left.
    fn mean(&self, sums: &PrefixSums, s: usize, from: f64, to: f64) -> Option<f64> {
        let (first, end) = (from.round(), to.round() + 1.0);
        let whole = end - first;
        let (first, end) = (first.max(0.0), end.min(self.across() as f64));
        if end <= first || 2.0 * (end - first) < whole {
            return None;
        }
        let (first, end) = (first as usize, end as usize);
        let sum = if self.rows {
            let line = &sums.rows[s * (self.width + 1)..];
            line[end] - line[first]
        } else {
            sums.cols[end * self.width + s] - sums.cols[first * self.width + s]
        };
        Some(f64::from(sum) / (end - first) as f64)
    }
}

/// The support of a line along every row (or column) of `walk`: whether an edge
/// pixel lies within [`SUPPORT_PX`] of it there.
fn support(walk: &Walk, edges: &[u8], heading: f64, offset: f64, out: &mut Vec<bool>) {
    let (u0, du) = walk.line(heading, offset);
    let across = walk.across() as i64;
    out.clear();
    out.extend((0..walk.along()).map(|s| {
        let u = u0 + s as f64 * du;
        if !u.is_finite() {
            return false;
        }
        let u = u.round() as i64;
        let (first, last) = ((u - SUPPORT_PX).max(0), (u + SUPPORT_PX).min(across - 1));
        (first..=last).any(|u| edges[walk.at(s, u as usize)] != 0)
    }));
}

/// Whether the band from `lo` to `hi` across row (column) `s` differs from both
/// sides in one of the planes: Some(true) brighter, Some(false) darker.
fn verdict(
    walk: &Walk,
    sums: &[PrefixSums],
    s: usize,
    lo: f64,
    hi: f64,
    contrast: f64,
) -> Option<bool> {
    let w = hi - lo;
    let margin = (MARGIN * w).max(MARGIN_MIN_PX);
    sums.iter().find_map(|plane| {
        let inside = walk.mean(plane, s, lo + margin, hi - margin)?;
        let left = walk.mean(plane, s, lo - margin - SIDE * w, lo - margin);
        let right = walk.mean(plane, s, hi + margin, hi + margin + SIDE * w);
        let (dl, dr) = match (left, right) {
            (Some(l), Some(r)) => (inside - l, inside - r),
            (Some(side), None) | (None, Some(side)) => (inside - side, inside - side),
            (None, None) => return None,
        };
        let differs = dl.abs().min(dr.abs()) >= contrast && dl.signum() == dr.signum();
        differs.then_some(dl > 0.0)
    })
}

/// Counted length of the band between lines `a` and `b` (heading, offset; `b`'s
/// heading within pi/2 of `a`'s) with their supports along `walk`, px; the count
/// stops early once it cannot exceed `beat`.
fn verified_length(
    (a, b): (Folded, Folded),
    (support_a, support_b): (&[bool], &[bool]),
    walk: &Walk,
    sums: &[PrefixSums],
    params: &BandParams,
    beat: usize,
) -> usize {
    let ((a0, da), (b0, db)) = (walk.line(a.0, a.1), walk.line(b.0, b.1));
    let (min_w, max_w) = (
        params.min_width * walk.width as f64,
        params.max_width * walk.width as f64,
    );
    let last = (walk.across() - 1) as f64;
    // Rows (columns) both lines are supported along, and how many of them are left.
    let supported = (0..walk.along())
        .step_by(STEP_PX)
        .filter(|&s| support_a[s] && support_b[s]);
    let mut left_to_see = supported.clone().count();
    let (mut brighter, mut darker) = (0usize, 0usize);
    for s in supported {
        if (brighter.max(darker) + left_to_see) * STEP_PX <= beat {
            break;
        }
        left_to_see -= 1;
        let (ua, ub) = (a0 + s as f64 * da, b0 + s as f64 * db);
        let (lo, hi) = if ua < ub { (ua, ub) } else { (ub, ua) };
        let w = hi - lo;
        if !(w >= min_w && w <= max_w && lo >= 0.0 && hi <= last) {
            continue;
        }
        match verdict(walk, sums, s, lo, hi, params.contrast) {
            Some(true) => brighter += 1,
            Some(false) => darker += 1,
            None => {}
        }
    }
    brighter.max(darker) * STEP_PX
}

/// The pipe's centre line among `lines` (pixel-index Hough form, strongest first)
/// of a `width` x `height` frame, from its edge map (non-zero on edges) and the
/// blurred planes the edges were found in; not detected when no band counts.
pub fn band_centre(
    lines: &[Line],
    planes: &[&[u8]],
    edges: &[u8],
    width: usize,
    height: usize,
    params: &BandParams,
    scratch: &mut BandScratch,
) -> CentreLine {
    let row_walk = Walk {
        width,
        height,
        rows: true,
    };
    let col_walk = Walk {
        rows: false,
        ..row_walk
    };
    scratch
        .candidates
        .resize_with(lines.len(), Candidate::default);
    for (c, line) in scratch.candidates.iter_mut().zip(lines) {
        (c.heading, c.offset) = heading_offset(line, width, height);
        support(&row_walk, edges, c.heading, c.offset, &mut c.rows);
        support(&col_walk, edges, c.heading, c.offset, &mut c.cols);
    }
    let candidates = &scratch.candidates;
    // The pair's two lines, the second unwrapped near the first, and the walk
    // along their bisector.
    let pair = |i: usize, j: usize| {
        let (a, b) = (&candidates[i], &candidates[j]);
        let a_line = (a.heading, a.offset);
        let b_line = unwrap_near(b.heading, b.offset, a.heading);
        let rows = bisector(a_line, b_line, width, height, 2).heading.abs() <= FRAC_PI_4;
        let (walk, sa, sb) = if rows {
            (row_walk, &a.rows, &b.rows)
        } else {
            (col_walk, &a.cols, &b.cols)
        };
        (a_line, b_line, walk, sa.as_slice(), sb.as_slice())
    };
    // Every pair close enough in angle, with the length both lines are supported
    // along: an upper bound of its counted length, so the search stops once no pair
    // left can beat the best.
    scratch.pairs.clear();
    for i in 0..candidates.len() {
        for j in i + 1..candidates.len() {
            let (a, b, _, sa, sb) = pair(i, j);
            if (b.0 - a.0).abs() > params.max_angle {
                continue;
            }
            let bound = (0..sa.len())
                .step_by(STEP_PX)
                .filter(|&s| sa[s] && sb[s])
                .count()
                * STEP_PX;
            scratch.pairs.push((bound, i, j));
        }
    }
    scratch
        .pairs
        .sort_unstable_by(|p, q| q.0.cmp(&p.0).then((p.1, p.2).cmp(&(q.1, q.2))));
    let min_length = (params.min_length * width.min(height) as f64).ceil() as usize;
    let mut built = [false; 2];
    // (counted length px, the two edges)
    let mut best: Option<(usize, Folded, Folded)> = None;
    for k in 0..scratch.pairs.len() {
        let (bound, i, j) = scratch.pairs[k];
        if bound < min_length || best.is_some_and(|b| bound <= b.0) {
            break;
        }
        let (a, b, walk, sa, sb) = pair(i, j);
        let beat = best.map_or(min_length.saturating_sub(1), |b| b.0);
        let sums = prefix_sums(&mut scratch.sums, &walk, planes, &mut built);
        let length = verified_length((a, b), (sa, sb), &walk, sums, params, beat);
        if length >= min_length && best.is_none_or(|best| length > best.0) {
            best = Some((length, a, b));
        }
    }
    if let Some((_, a, b)) = best {
        return bisector(a, b, width, height, 2);
    }
    if params.border_max_width <= 0.0 {
        return CentreLine::default();
    }
    // No band: a pipe cut by the image's border shows one edge, and the band from it
    // to the border (checked against the side beyond the edge only) is as wide as
    // the part in view, at most `border_max_width`.
    let cut = BandParams {
        max_width: params.max_width.min(params.border_max_width),
        ..*params
    };
    let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    scratch.border.clear();
    scratch.border.resize(width.max(height), true);
    let mut best: Option<(usize, Folded)> = None;
    for c in candidates {
        // The borders as lines (heading, offset): left and right, or top and bottom.
        let (walk, support, borders) = if c.heading.abs() <= FRAC_PI_4 {
            (row_walk, &c.rows, [(0.0, -cx), (0.0, cx)])
        } else {
            (col_walk, &c.cols, [(-FRAC_PI_2, cy), (-FRAC_PI_2, -cy)])
        };
        let edge = (c.heading, c.offset);
        for (heading, offset) in borders {
            let border = unwrap_near(heading, offset, edge.0);
            if (border.0 - edge.0).abs() > params.max_angle {
                continue;
            }
            let beat = best.map_or(min_length.saturating_sub(1), |b| b.0);
            let sums = prefix_sums(&mut scratch.sums, &walk, planes, &mut built);
            let along = &scratch.border[..walk.along()];
            let length = verified_length((edge, border), (support, along), &walk, sums, &cut, beat);
            if length >= min_length && best.is_none_or(|best| length > best.0) {
                best = Some((length, edge));
            }
        }
    }
    // The edge itself is the centre line, as the histogram's for one edge.
    best.map_or_else(CentreLine::default, |(_, edge)| {
        bisector(edge, edge, width, height, 1)
    })
}

#[cfg(test)]
mod tests {
    use crate::{Extraction, Extractor, ExtractorParams};

    const W: usize = 320;
    const H: usize = 240;

    /// Sand ripples across the view at row `y`: a sawtooth of period `period` px,
    /// rising from 90 to 110 (too gently for an edge) and dropping back (the steep
    /// lee face, an edge).
    fn ripple(y: usize, period: usize) -> u8 {
        (90 + 20 * (y % period) / period) as u8
    }

    /// A 320 x 240 frame of ripples with a pipe 40 px wide and dark (50) running
    /// down it, leaning 5 deg right.
    fn ripples_and_pipe(period: usize) -> Vec<u8> {
        let lean = 5f64.to_radians().tan();
        (0..W * H)
            .map(|i| {
                let (x, y) = ((i % W) as f64, (i / W) as f64);
                let axis = 160.0 + (120.0 - y) * lean;
                if (x - axis).abs() < 20.0 {
                    50
                } else {
                    ripple(i / W, period)
                }
            })
            .collect()
    }

    fn extract(params: ExtractorParams, grey: &[u8]) -> Extraction {
        let mut x = Extractor::new(params).unwrap();
        let mut out = Extraction::default();
        x.extract_grey(grey, W, H, &mut out);
        out
    }

    #[test]
    fn the_band_finds_the_pipe_where_the_histogram_follows_the_ripples() {
        for period in [12, 16, 24] {
            let grey = ripples_and_pipe(period);
            let band = extract(ExtractorParams::default(), &grey).centre;
            assert!(band.detected, "period {period}");
            assert!(
                (band.heading - 5f64.to_radians()).abs() < 1f64.to_radians(),
                "period {period}: {band:?}"
            );
            // The pipe's axis crosses the image centre.
            assert!(band.distance_to_centre < 2.0, "period {period}: {band:?}");
            assert!(
                (band.spread - 40.0).abs() < 3.0,
                "period {period}: {band:?}"
            );
            // The ripples' lines outnumber the pipe's two edges in the histogram.
            let histogram = extract(ExtractorParams::paper(), &grey).centre;
            assert!(
                (histogram.heading.abs() - std::f64::consts::FRAC_PI_2).abs() < 1f64.to_radians(),
                "period {period}: {histogram:?}"
            );
        }
    }

    #[test]
    fn no_band_means_no_pipe() {
        // Ripples alone, and a single step edge (the seabed's edge of a shadow): lines,
        // but nothing that is a band.
        let ripples: Vec<u8> = (0..W * H).map(|i| ripple(i / W, 16)).collect();
        let step: Vec<u8> = (0..W * H)
            .map(|i| if i % W < 150 { 60 } else { 140 })
            .collect();
        for (name, grey) in [("ripples", ripples), ("step", step)] {
            let out = extract(ExtractorParams::default(), &grey);
            assert!(!out.lines.is_empty(), "{name}");
            assert!(!out.centre.detected, "{name}: {:?}", out.centre);
        }
        // A band too narrow for a pipe (2 % of the width) is not one either.
        let narrow: Vec<u8> = (0..W * H)
            .map(|i| {
                if (150..156).contains(&(i % W)) {
                    30
                } else {
                    120
                }
            })
            .collect();
        assert!(!extract(ExtractorParams::default(), &narrow).centre.detected);
        let wide_enough = ExtractorParams {
            band_min_width: 0.01,
            ..ExtractorParams::default()
        };
        assert!(extract(wide_enough, &narrow).centre.detected);
    }

    #[test]
    fn a_pipe_cut_by_the_border_is_its_one_edge() {
        // A dark pipe whose right edge runs down x = 30 (pixel corners), the rest of
        // it beyond the left border.
        let grey: Vec<u8> = (0..W * H)
            .map(|i| if i % W < 30 { 40 } else { 120 })
            .collect();
        let c = extract(ExtractorParams::default(), &grey).centre;
        assert!(c.detected && c.heading.abs() < 1e-9, "{c:?}");
        assert!((c.rho - 30.0).abs() <= 1.0 && c.spread == 0.0, "{c:?}");
        let no_border = ExtractorParams {
            band_border_max_width: 0.0,
            ..ExtractorParams::default()
        };
        assert!(!extract(no_border, &grey).centre.detected);
        // Wider than a pipe cut by the border: an edge of the seabed.
        let wide: Vec<u8> = (0..W * H)
            .map(|i| if i % W < 100 { 40 } else { 120 })
            .collect();
        assert!(!extract(ExtractorParams::default(), &wide).centre.detected);
    }

    #[test]
    fn a_pipe_only_its_colour_sets_apart_is_found_in_colour() {
        // A rust-brown pipe on green weed of the same luma (105 and 108): the luma
        // frame hardly sees it, the red-green plane does.
        let (pipe, weed) = ([170u8, 85, 40], [60u8, 140, 70]);
        let rgb: Vec<u8> = (0..W * H)
            .flat_map(|i| {
                if (140..190).contains(&(i % W)) {
                    pipe
                } else {
                    weed
                }
            })
            .collect();
        let view = auv_msgs::image::ImageView::new("rgb8", W as u32, H as u32, 3 * W as u32, &rgb)
            .unwrap();
        let mut out = Extraction::default();
        let mut colour = Extractor::new(ExtractorParams::default()).unwrap();
        colour.extract(&view, &mut out);
        assert!(
            out.centre.detected && out.centre.heading.abs() < 1e-9,
            "{:?}",
            out.centre
        );
        // Pixel corners 140..190: the axis at 165, 5 px left of the centre.
        assert!((out.centre.rho - 165.0).abs() <= 1.0, "{:?}", out.centre);
        let luma = ExtractorParams {
            colour_edges: false,
            grey_weights: [0.299, 0.587, 0.114],
            ..ExtractorParams::default()
        };
        let mut grey = Extractor::new(luma).unwrap();
        grey.extract(&view, &mut out);
        assert!(!out.centre.detected, "{:?}", out.centre);
    }
}
