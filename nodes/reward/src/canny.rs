//! Canny edge detection with OpenCV's rules (`cv::Canny`, aperture 3): 3x3 Sobel with
//! replicated borders, L1 (|dx| + |dy|) or L2 magnitude, non-maximum suppression in
//! four directions decided in 15-bit fixed point (tan 22.5 deg = 13573 / 2^15), the
//! thresholds compared strictly (m > low, m > high), hysteresis over 8-connected
//! neighbours. Rows stream through three-row ring buffers so the working set stays
//! in L1, and the per-pixel work is branch-free so it vectorises.

use auv_msgs::dispatched;

/// Edge pixels of one frame, in row-major order (what the Hough transform votes
/// with), px from the top-left pixel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Edges {
    pub width: usize,
    pub height: usize,
    pub xs: Vec<i32>,
    pub ys: Vec<i32>,
}

impl Edges {
    /// Number of edge pixels.
    pub fn len(&self) -> usize {
        self.xs.len()
    }

    /// True when no pixel is an edge.
    pub fn is_empty(&self) -> bool {
        self.xs.is_empty()
    }

    /// The edge map as an 8-bit image, 255 on edges (OpenCV's output format).
    pub fn to_image(&self) -> Vec<u8> {
        let mut out = vec![0u8; self.width * self.height];
        for (&x, &y) in self.xs.iter().zip(&self.ys) {
            out[y as usize * self.width + x as usize] = 255;
        }
        out
    }
}

/// Canny thresholds on the gradient magnitude (Sobel units: an ideal step of height
/// h grey levels gives an L1 magnitude of 4 h).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CannyThresholds {
    pub low: f64,
    pub high: f64,
    /// Euclidean instead of L1 magnitude (OpenCV's `L2gradient`).
    pub l2_gradient: bool,
}

impl CannyThresholds {
    /// The integer thresholds compared against the magnitude, as OpenCV derives
    /// them: swapped if out of order, squared for L2 magnitude, floored.
    fn integer(&self) -> (i32, i32) {
        let (mut low, mut high) = (self.low.min(self.high), self.low.max(self.high));
        if self.l2_gradient {
            low = low.min(32767.0);
            high = high.min(32767.0);
            if low > 0.0 {
                low *= low;
            }
            if high > 0.0 {
                high *= high;
            }
        }
        (low.floor() as i32, high.floor() as i32)
    }
}

/// Map states, as OpenCV's: maybe an edge (above low, a local maximum), not an
/// edge, an edge.
const CANDIDATE: u8 = 0;
const NOT_EDGE: u8 = 1;
const EDGE: u8 = 2;

/// tan(22.5 deg) in 15-bit fixed point.
const TG22: i32 = 13573;
#[cfg(test)]
const SHIFT: i32 = 15;

/// Reusable buffers of the detector.
#[derive(Debug, Default)]
pub struct CannyScratch {
    /// Source with a one-pixel replicated border, (w + 2) x (h + 2).
    padded: Vec<u8>,
    /// Three rows of dx and dy (w each), and of magnitude (w + 2, zero ends).
    dx: [Vec<i16>; 3],
    dy: [Vec<i16>; 3],
    mags: Rings,
    /// (w + 2) x (h + 2) states; the frame stays NOT_EDGE.
    map: Vec<u8>,
    stack: Vec<u32>,
}

/// Magnitude rows of both kinds.
#[derive(Debug, Default)]
struct Rings {
    l1: [Vec<i16>; 3],
    l2: [Vec<i32>; 3],
}

/// A gradient magnitude: L1 fits i16 (at most 2 x 1020), so its rows vectorise twice
/// as wide; L2 (squared) needs i32.
trait Magnitude: Copy + Ord + Default + std::ops::Add<Output = Self> + From<bool> {
    fn of(gx: i16, gy: i16) -> Self;
    /// An integer threshold in this type's range (comparisons unchanged).
    fn threshold(t: i32) -> Self;
    fn ring(rings: &mut Rings) -> &mut [Vec<Self>; 3];
    /// `if c { a } else { b }` as bit operations on the values: a plain `if` over two
    /// loads is turned into a load from a selected address, which does not vectorise.
    fn pick(c: bool, a: Self, b: Self) -> Self;
}

impl Magnitude for i16 {
    #[inline(always)]
    fn of(gx: i16, gy: i16) -> i16 {
        gx.abs() + gy.abs()
    }

    fn threshold(t: i32) -> i16 {
        t.clamp(-1, i32::from(i16::MAX)) as i16
    }

    fn ring(rings: &mut Rings) -> &mut [Vec<i16>; 3] {
        &mut rings.l1
    }

    #[inline(always)]
    fn pick(c: bool, a: i16, b: i16) -> i16 {
        let mask = -i16::from(c);
        (a & mask) | (b & !mask)
    }
}

impl Magnitude for i32 {
    #[inline(always)]
    fn of(gx: i16, gy: i16) -> i32 {
        let (gx, gy) = (i32::from(gx), i32::from(gy));
        gx * gx + gy * gy
    }

    fn threshold(t: i32) -> i32 {
        t
    }

    fn ring(rings: &mut Rings) -> &mut [Vec<i32>; 3] {
        &mut rings.l2
    }

    #[inline(always)]
    fn pick(c: bool, a: i32, b: i32) -> i32 {
        let mask = -i32::from(c);
        (a & mask) | (b & !mask)
    }
}

/// Finds the edges of the `width` x `height` grey image `src` into `edges`.
pub fn canny(
    thresholds: &CannyThresholds,
    src: &[u8],
    width: usize,
    height: usize,
    edges: &mut Edges,
    scratch: &mut CannyScratch,
) {
    assert_eq!(src.len(), width * height, "image size");
    if thresholds.l2_gradient {
        canny_l2(thresholds, src, width, height, edges, scratch);
    } else {
        canny_l1(thresholds, src, width, height, edges, scratch);
    }
}

dispatched! {
    fn canny_l1(
        thresholds: &CannyThresholds,
        src: &[u8],
        width: usize,
        height: usize,
        edges: &mut Edges,
        scratch: &mut CannyScratch,
    ) => canny_impl::<i16>
}

dispatched! {
    fn canny_l2(
        thresholds: &CannyThresholds,
        src: &[u8],
        width: usize,
        height: usize,
        edges: &mut Edges,
        scratch: &mut CannyScratch,
    ) => canny_impl::<i32>
}

#[inline(always)]
fn canny_impl<M: Magnitude>(
    thresholds: &CannyThresholds,
    src: &[u8],
    w: usize,
    h: usize,
    edges: &mut Edges,
    s: &mut CannyScratch,
) {
    let (low, high) = thresholds.integer();
    let (low, high) = (M::threshold(low), M::threshold(high));
    pad_replicate(src, w, h, &mut s.padded);
    let stride = w + 2;
    s.map.clear();
    s.map.resize(stride * (h + 2), NOT_EDGE);
    let mag = M::ring(&mut s.mags);
    for ((dx, dy), m) in s.dx.iter_mut().zip(&mut s.dy).zip(mag.iter_mut()) {
        dx.resize(w, 0);
        dy.resize(w, 0);
        m.clear();
        m.resize(w + 2, M::default());
    }
    s.stack.clear();
    // Ring slot of image row y is y % 3; row -1 (slot 2) stays zero magnitude.
    sobel_row(
        &s.padded,
        stride,
        0,
        &mut s.dx[0],
        &mut s.dy[0],
        &mut mag[0],
    );
    for y in 0..h {
        let (cur, next, prev) = (y % 3, (y + 1) % 3, (y + 2) % 3);
        if y + 1 < h {
            let (dx, dy, m) = (&mut s.dx[next], &mut s.dy[next], &mut mag[next]);
            sobel_row(&s.padded, stride, y + 1, dx, dy, m);
        } else {
            mag[next].fill(M::default());
        }
        if y == 0 {
            mag[prev].fill(M::default());
        }
        let map_row = &mut s.map[(y + 1) * stride + 1..(y + 1) * stride + 1 + w];
        suppress_row(
            [&mag[prev], &mag[cur], &mag[next]],
            &s.dx[cur],
            &s.dy[cur],
            low,
            high,
            map_row,
        );
        let base = ((y + 1) * stride + 1) as u32;
        let stack = &mut s.stack;
        for_each_edge(map_row, |x| stack.push(base + x as u32));
    }
    hysteresis(&mut s.map, stride, &mut s.stack);
    edges.width = w;
    edges.height = h;
    edges.xs.clear();
    edges.ys.clear();
    for y in 0..h {
        let row = &s.map[(y + 1) * stride + 1..(y + 1) * stride + 1 + w];
        for_each_edge(row, |x| {
            edges.xs.push(x as i32);
            edges.ys.push(y as i32);
        });
    }
}

/// Copies `src` into `padded` with a one-pixel border replicating the edge pixels.
#[inline(always)]
fn pad_replicate(src: &[u8], w: usize, h: usize, padded: &mut Vec<u8>) {
    let stride = w + 2;
    padded.resize(stride * (h + 2), 0);
    for y in 0..h + 2 {
        let sy = y.saturating_sub(1).min(h - 1);
        let row = &src[sy * w..(sy + 1) * w];
        let out = &mut padded[y * stride..(y + 1) * stride];
        out[1..=w].copy_from_slice(row);
        out[0] = row[0];
        out[w + 1] = row[w - 1];
    }
}

/// Sobel derivatives and magnitude of image row `y` (padded row y + 1 is its centre).
#[inline(always)]
fn sobel_row<M: Magnitude>(
    padded: &[u8],
    stride: usize,
    y: usize,
    dx: &mut [i16],
    dy: &mut [i16],
    mag: &mut [M],
) {
    let w = stride - 2;
    let r0 = &padded[y * stride..(y + 1) * stride];
    let r1 = &padded[(y + 1) * stride..(y + 2) * stride];
    let r2 = &padded[(y + 2) * stride..(y + 3) * stride];
    let mag = &mut mag[1..=w];
    for x in 0..w {
        let p = |r: &[u8], i: usize| i16::from(r[x + i]);
        let gx = (p(r0, 2) - p(r0, 0)) + 2 * (p(r1, 2) - p(r1, 0)) + (p(r2, 2) - p(r2, 0));
        let gy = (p(r2, 0) + 2 * p(r2, 1) + p(r2, 2)) - (p(r0, 0) + 2 * p(r0, 1) + p(r0, 2));
        dx[x] = gx;
        dy[x] = gy;
        mag[x] = M::of(gx, gy);
    }
}

/// Non-maximum suppression and thresholds of one row, branch-free: each pixel picks
/// its two neighbours across the gradient (horizontal, vertical or one of the
/// diagonals) with selects. Writes CANDIDATE, EDGE (above high) or NOT_EDGE.
#[inline(always)]
fn suppress_row<M: Magnitude>(
    mag: [&[M]; 3],
    dx: &[i16],
    dy: &[i16],
    low: M,
    high: M,
    map: &mut [u8],
) {
    let w = map.len();
    // Every neighbour as its own slice of exactly w, so the loop has no bounds checks.
    let [up, mid, down] = mag;
    let (ul, uc, ur) = (&up[..w], &up[1..w + 1], &up[2..w + 2]);
    let (ml, m, mr) = (&mid[..w], &mid[1..w + 1], &mid[2..w + 2]);
    let (dl, dc, dr) = (&down[..w], &down[1..w + 1], &down[2..w + 2]);
    let (dx, dy) = (&dx[..w], &dy[..w]);
    for x in 0..w {
        let v = m[x];
        let (gx, gy) = (dx[x], dy[x]);
        let (horizontal, vertical) = direction(gx.unsigned_abs(), gy.unsigned_abs());
        // Same-sign derivatives: the gradient runs along the main diagonal.
        let main = (gx ^ gy) >= 0;
        let da = M::pick(main, ul[x], ur[x]);
        let db = M::pick(main, dr[x], dl[x]);
        let a = M::pick(horizontal, ml[x], M::pick(vertical, uc[x], da));
        let b = M::pick(horizontal, mr[x], M::pick(vertical, dc[x], db));
        // OpenCV: strict against the first neighbour; against the second non-strict
        // (v + 1 > b) except on diagonals.
        let diagonal = !horizontal && !vertical;
        let maximum = (v > a) & (v + M::from(!diagonal) > b);
        let candidate = (v > low) & maximum;
        let strong = candidate & (v > high);
        // NOT_EDGE 1, CANDIDATE 0, EDGE 2.
        map[x] = u8::from(!candidate) + 2 * u8::from(strong);
    }
}

/// OpenCV's direction test (horizontal: |dy| 2^15 < |dx| TG22; vertical:
/// |dy| 2^15 > |dx| (TG22 + 2^16)) in 16-bit lanes: with q = floor(|dx| TG22 / 2^15),
/// which never divides exactly for 0 < |dx| <= 1020, horizontal is |dy| <= q (and
/// |dx| > 0) and vertical is |dy| > 2 |dx| + q.
#[inline(always)]
fn direction(ax: u16, ay: u16) -> (bool, bool) {
    let q = ((u32::from(ax) * (2 * TG22 as u32)) >> 16) as u16;
    ((ay <= q) & (ax > 0), ay > 2 * ax + q)
}

/// Calls `f` with the index of every EDGE byte of `row`, eight bytes at a time: the
/// states are 0, 1 and 2, so a word with no bit 1 set in any byte has no edge.
#[inline(always)]
fn for_each_edge(row: &[u8], mut f: impl FnMut(usize)) {
    const BIT1: u64 = 0x0202_0202_0202_0202;
    let mut words = row.chunks_exact(8);
    for (k, word) in words.by_ref().enumerate() {
        let mut bits = u64::from_le_bytes(word.try_into().expect("8 bytes")) & BIT1;
        while bits != 0 {
            f(k * 8 + (bits.trailing_zeros() / 8) as usize);
            bits &= bits - 1;
        }
    }
    let base = row.len() - words.remainder().len();
    for (i, &v) in words.remainder().iter().enumerate() {
        if v == EDGE {
            f(base + i);
        }
    }
}

/// Grows edges from the strong pixels on `stack` through 8-connected candidates.
fn hysteresis(map: &mut [u8], stride: usize, stack: &mut Vec<u32>) {
    let s = stride as isize;
    let offsets = [-s - 1, -s, -s + 1, -1, 1, s - 1, s, s + 1];
    while let Some(i) = stack.pop() {
        for o in offsets {
            let j = (i as isize + o) as usize;
            if map[j] == CANDIDATE {
                map[j] = EDGE;
                stack.push(j as u32);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detect(src: &[u8], w: usize, h: usize, low: f64, high: f64) -> Edges {
        let mut edges = Edges::default();
        let t = CannyThresholds {
            low,
            high,
            l2_gradient: false,
        };
        canny(&t, src, w, h, &mut edges, &mut CannyScratch::default());
        edges
    }

    #[test]
    fn a_vertical_step_gives_one_edge_column() {
        // Dark left half, bright right half: the gradient peaks on both columns next
        // to the step; NMS keeps the left one (strict on the left neighbour only).
        let (w, h) = (12, 8);
        let src: Vec<u8> = (0..w * h)
            .map(|i| if i % w < 6 { 20 } else { 120 })
            .collect();
        let e = detect(&src, w, h, 50.0, 150.0);
        assert_eq!(e.len(), h);
        assert!(e.xs.iter().all(|&x| x == 5), "{:?}", e.xs);
        assert_eq!(e.ys, (0..h as i32).collect::<Vec<_>>());
        // Below the low threshold nothing is found.
        assert!(detect(&src, w, h, 400.0, 500.0).is_empty());
    }

    #[test]
    fn weak_edges_survive_only_when_connected_to_strong_ones() {
        // A horizontal step between rows 3 and 4: 50 levels (magnitude 200, strong)
        // on the left half, 25 (magnitude 100, weak) on the right half.
        let (w, h) = (20, 10);
        let step = |strong_left: bool| -> Vec<u8> {
            (0..w * h)
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    let rise = if strong_left && x < 10 { 50 } else { 25 };
                    if y < 4 { 10 } else { 10 + rise }
                })
                .collect()
        };
        let e = detect(&step(true), w, h, 60.0, 150.0);
        // The weak half (x >= 11, past the corner where the edge turns down) is kept
        // through its 8-connection to the strong half.
        let weak_half = e.xs.iter().zip(&e.ys).filter(|&(&x, &y)| y == 3 && x >= 11);
        assert_eq!(weak_half.count(), w - 11, "{e:?}");
        // Weak everywhere: nothing.
        assert!(detect(&step(false), w, h, 60.0, 150.0).is_empty());
    }

    #[test]
    fn sixteen_bit_direction_test_is_opencvs() {
        for ax in 0..=1020i32 {
            for ay in 0..=1020i32 {
                let tg22 = ax * TG22;
                let expected = (
                    (ay << SHIFT) < tg22,
                    (ay << SHIFT) > tg22 + (ax << (SHIFT + 1)),
                );
                assert_eq!(direction(ax as u16, ay as u16), expected, "{ax} {ay}");
            }
        }
    }

    #[test]
    fn thresholds_follow_opencv() {
        let t = CannyThresholds {
            low: 150.5,
            high: 50.9,
            l2_gradient: false,
        };
        assert_eq!(t.integer(), (50, 150));
        let t = CannyThresholds {
            l2_gradient: true,
            ..t
        };
        assert_eq!(t.integer(), (2590, 22650));
    }
}
