//! The pipe's centre line from its Hough lines (paper section IV.C.1): a histogram of
//! line angles, the modal bin's lines are the pipe's edges, and the centre line runs
//! midway between the nearest and farthest of them. The paper takes their mean angle
//! and the middle of their positions, which is exact for parallel edges; under
//! perspective a pipe's edges converge towards its vanishing point, so here the centre
//! line is the bisector of the two extreme lines: the same line when they are
//! parallel, and still the pipe's axis when they are not.
//!
//! Angles are folded so that the same image line always lands in the same bin: a
//! line's normal angle theta in [0, pi) becomes the heading psi in [-pi/2, pi/2)
//! (theta - pi for theta >= pi/2, with the normal flipped), the angle between the
//! line and the image's vertical axis, which for a forward-looking camera is the
//! vehicle's forward axis. Bins are centred on multiples of the bin width and wrap
//! around, so a pipe along the forward axis (psi = 0) sits in the middle of bin 0
//! instead of on the edge between the first and last bins, and lines at +-90 deg
//! share a bin. Positions are measured from the image centre, so d_c, the distance
//! from the image centre to the centre line, is the absolute position.

use crate::hough::Line;
use std::f64::consts::{FRAC_PI_2, PI};

/// How the centre line is chosen from the lines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentreLineParams {
    /// Histogram bins over 180 deg (the paper's 36, 5 deg each).
    pub bins: usize,
    /// Width of the modal window in bins (odd). 1 is the paper's single bin; wider
    /// keeps the two edges of a pipe together when perspective makes them converge
    /// by more than a bin.
    pub window_bins: usize,
}

impl Default for CentreLineParams {
    fn default() -> CentreLineParams {
        CentreLineParams {
            bins: 36,
            window_bins: 7,
        }
    }
}

/// The centre line found in one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CentreLine {
    /// False when no line was found; every other field is then 0.
    pub detected: bool,
    /// Angle of the line from the image's vertical (forward) axis, positive when the
    /// line leans right towards the top of the image, in [-pi/2, pi/2), rad.
    pub heading: f64,
    /// Signed distance of the line from the image centre along the normal
    /// (cos heading, sin heading) in x right, y down, px.
    pub offset: f64,
    /// Hough form in pixel-corner coordinates (x cos theta + y sin theta = rho, origin
    /// at the top-left corner of the top-left pixel, theta in [0, pi)), px and rad,
    /// as `auv_msgs/CenterLine` and the camera's ground truth report it.
    pub rho: f64,
    pub theta: f64,
    /// Distance from the image centre to the line (d_c), px.
    pub distance_to_centre: f64,
    /// Lines the centre line came from: the modal window's (the histogram), 2 (a
    /// band), 1 (a pipe cut by the border).
    pub num_lines: usize,
    /// Spread between the nearest and farthest of them, px: about the pipe's apparent
    /// width when both edges were found, near 0 for one edge only.
    pub spread: f64,
}

/// A line as a heading and a signed offset from the image centre.
#[derive(Debug, Clone, Copy)]
struct Folded {
    heading: f64,
    offset: f64,
    bin: usize,
}

/// Folds a Hough line in pixel-index coordinates (OpenCV's) of a `width` x `height`
/// image.
fn fold(line: &Line, width: usize, height: usize, bin_width: f64, bins: usize) -> Folded {
    let (heading, offset) = heading_offset(line, width, height);
    let bin = ((heading / bin_width).round() as isize).rem_euclid(bins as isize) as usize;
    Folded {
        heading,
        offset,
        bin,
    }
}

/// A Hough line in pixel-index coordinates of a `width` x `height` image as its
/// folded heading and its signed offset from the image centre.
pub(crate) fn heading_offset(line: &Line, width: usize, height: usize) -> (f64, f64) {
    // The image centre in pixel-index coordinates.
    let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
    let offset = line.rho - (cx * line.theta.cos() + cy * line.theta.sin());
    if line.theta >= FRAC_PI_2 {
        (line.theta - PI, -offset)
    } else {
        (line.theta, offset)
    }
}

/// Moves a heading by multiples of pi to within pi/2 of `centre` (flipping the
/// offset with the normal each time).
pub(crate) fn unwrap_near(mut heading: f64, mut offset: f64, centre: f64) -> (f64, f64) {
    while heading - centre >= FRAC_PI_2 {
        heading -= PI;
        offset = -offset;
    }
    while heading - centre < -FRAC_PI_2 {
        heading += PI;
        offset = -offset;
    }
    (heading, offset)
}

/// Finds the centre line among `lines` (pixel-index Hough form, any order) of a
/// `width` x `height` image.
pub fn centre_line(
    lines: &[Line],
    width: usize,
    height: usize,
    params: &CentreLineParams,
) -> CentreLine {
    if lines.is_empty() {
        return CentreLine::default();
    }
    let bins = params.bins;
    let bin_width = PI / bins as f64;
    let folded: Vec<Folded> = lines
        .iter()
        .map(|l| fold(l, width, height, bin_width, bins))
        .collect();
    let mut count = vec![0usize; bins];
    let mut votes = vec![0u64; bins];
    for (f, l) in folded.iter().zip(lines) {
        count[f.bin] += 1;
        votes[f.bin] += u64::from(l.votes);
    }
    let half = params.window_bins / 2;
    let window = |c: usize| (c + bins - half..=c + bins + half).map(move |b| b % bins);
    // The modal window: most lines, then most votes.
    let modal = (0..bins)
        .max_by_key(|&c| {
            let n: usize = window(c).map(|b| count[b]).sum();
            let v: u64 = window(c).map(|b| votes[b]).sum();
            (n, v, std::cmp::Reverse(c))
        })
        .expect("at least one bin");
    let in_window: Vec<usize> = window(modal).collect();
    let centre = {
        let c = modal as f64 * bin_width;
        if c >= FRAC_PI_2 { c - PI } else { c }
    };
    let family: Vec<(f64, f64)> = folded
        .iter()
        .filter(|f| in_window.contains(&f.bin))
        .map(|f| unwrap_near(f.heading, f.offset, centre))
        .collect();
    // The nearest and farthest lines, and the bisector between them.
    let cmp = |p: &&(f64, f64), q: &&(f64, f64)| p.1.total_cmp(&q.1);
    let near = *family
        .iter()
        .min_by(cmp)
        .expect("the modal window has a line");
    let far = *family
        .iter()
        .max_by(cmp)
        .expect("the modal window has a line");
    bisector(near, far, width, height, family.len())
}

/// The centre line between two edges given as (heading, offset from the image
/// centre), `far`'s heading within pi/2 of `near`'s: the points equidistant from
/// both satisfy (n_a + n_b) . p = o_a + o_b. `num_lines` is what the result reports
/// as the lines it came from.
pub(crate) fn bisector(
    near: (f64, f64),
    far: (f64, f64),
    width: usize,
    height: usize,
    num_lines: usize,
) -> CentreLine {
    let (nx, ny) = (near.0.cos() + far.0.cos(), near.0.sin() + far.0.sin());
    let norm = nx.hypot(ny);
    let (heading, offset) = unwrap_near(ny.atan2(nx), (near.1 + far.1) / norm, 0.0);
    // Pixel-corner Hough form: the centre is at (w/2, h/2) there.
    let (theta, normal_sign) = if heading < 0.0 {
        (heading + PI, -1.0)
    } else {
        (heading, 1.0)
    };
    let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
    let rho = normal_sign * offset + cx * theta.cos() + cy * theta.sin();
    CentreLine {
        detected: true,
        heading,
        offset,
        rho,
        theta,
        distance_to_centre: offset.abs(),
        num_lines,
        spread: (far.1 - near.1).abs(),
    }
}

/// Half the image diagonal (the paper's d_max), px.
pub fn half_diagonal(width: usize, height: usize) -> f64 {
    0.5 * (width as f64).hypot(height as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(rho: f64, theta_deg: f64) -> Line {
        Line {
            rho,
            theta: theta_deg.to_radians(),
            votes: 100,
        }
    }

    const W: usize = 321;
    const H: usize = 241;

    #[test]
    fn two_vertical_edges_give_their_middle() {
        // Pixel-index centre (160, 120); edges at x = 150 and x = 180.
        let c = centre_line(
            &[line(150.0, 0.0), line(180.0, 0.0)],
            W,
            H,
            &Default::default(),
        );
        assert!(c.detected);
        assert_eq!((c.heading, c.offset, c.num_lines), (0.0, 5.0, 2));
        assert_eq!(c.distance_to_centre, 5.0);
        assert_eq!(c.spread, 30.0);
        // Pixel-corner form: x = 165.5.
        assert!((c.rho - 165.5).abs() < 1e-12 && c.theta == 0.0, "{c:?}");
    }

    #[test]
    fn a_near_vertical_pipe_does_not_split_over_the_wrap() {
        // Edges at theta 1 deg and 179 deg (leaning opposite ways): with the paper's
        // [0, 180) bins they would fall into bins 0 and 35.
        let lines = [line(150.0, 1.0), line(-178.0, 179.0), line(30.0, 60.0)];
        let params = CentreLineParams {
            bins: 36,
            window_bins: 1,
        };
        let c = centre_line(&lines, W, H, &params);
        assert_eq!(c.num_lines, 2, "{c:?}");
        assert!(c.heading.abs() < 1e-12, "{c:?}");
        // Offsets from the centre: 150 - (160 cos 1 + 120 sin 1) and
        // -(-178 - (160 cos 179 + 120 sin 179)); the bisector's normal is the sum of
        // the two, of length 2 cos 1 deg.
        let o1 = 150.0 - (160.0 * 1f64.to_radians().cos() + 120.0 * 1f64.to_radians().sin());
        let t = 179f64.to_radians();
        let o2 = 178.0 + 160.0 * t.cos() + 120.0 * t.sin();
        let expected = (o1 + o2) / (2.0 * 1f64.to_radians().cos());
        assert!((c.offset - expected).abs() < 1e-9, "{c:?} {o1} {o2}");
    }

    #[test]
    fn horizontal_lines_share_a_bin_across_plus_minus_90() {
        // theta 89 deg and 91 deg: headings +89 and -89, one line family at 90 deg.
        let lines = [line(100.0, 89.0), line(140.0, 91.0)];
        let c = centre_line(&lines, W, H, &Default::default());
        assert_eq!(c.num_lines, 2);
        assert!((c.heading.abs() - FRAC_PI_2).abs() < 1e-9, "{c:?}");
        assert!((c.theta - FRAC_PI_2).abs() < 1e-9, "{c:?}");
    }

    #[test]
    fn the_majority_family_wins_over_texture_lines() {
        let lines = [
            line(150.0, 10.0),
            line(160.0, 11.0),
            line(172.0, 9.0),
            line(40.0, 60.0),
            line(90.0, 120.0),
        ];
        let c = centre_line(&lines, W, H, &Default::default());
        assert_eq!(c.num_lines, 3);
        // The bisector of the extremes (10 and 9 deg).
        assert!((c.heading - 9.5f64.to_radians()).abs() < 1e-9, "{c:?}");
        assert!(!centre_line(&[], W, H, &Default::default()).detected);
    }

    #[test]
    fn converging_edges_give_the_axis() {
        // The edges of a pipe in perspective, meeting at the vanishing point (160, -200)
        // (pixel indices), at 8 deg either side of the vertical: the centre line is the
        // vertical through the vanishing point, x = 160, 0.5 px off the image centre.
        let edge = |deg: f64| {
            let theta = deg.rem_euclid(180.0);
            let t = theta.to_radians();
            line(160.0 * t.cos() - 200.0 * t.sin(), theta)
        };
        let c = centre_line(&[edge(8.0), edge(-8.0)], W, H, &Default::default());
        assert!(c.heading.abs() < 1e-9, "{c:?}");
        assert!((c.rho - 160.5).abs() < 1e-9, "{c:?}");
        assert_eq!(c.num_lines, 2);
    }

    #[test]
    fn corner_form_describes_the_same_line() {
        for (rho, theta) in [(150.0, 20.0), (-40.0, 150.0), (10.0, 95.0), (200.0, 45.0)] {
            let c = centre_line(&[line(rho, theta)], W, H, &Default::default());
            // A point on the input line (pixel indices) shifted by half a pixel lies on
            // the output line (pixel corners).
            let t = f64::to_radians(theta);
            let (px, py) = (
                rho * t.cos() + 30.0 * -t.sin(),
                rho * t.sin() + 30.0 * t.cos(),
            );
            let residual = (px + 0.5) * c.theta.cos() + (py + 0.5) * c.theta.sin() - c.rho;
            assert!(residual.abs() < 1e-9, "{rho} {theta}: {c:?}");
            assert!((0.0..PI).contains(&c.theta));
            let (cx, cy) = (W as f64 / 2.0, H as f64 / 2.0);
            let d = (cx * c.theta.cos() + cy * c.theta.sin() - c.rho).abs();
            assert!((d - c.distance_to_centre).abs() < 1e-9);
        }
    }
}
