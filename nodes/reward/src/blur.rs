//! Separable Gaussian blur of 8-bit grey images in fixed point, the arithmetic
//! of OpenCV's bit-exact `GaussianBlur` for 8-bit images: the kernel is quantised to
//! Q8 (taps sum to 256), the horizontal pass keeps 8 fraction bits in u16, the
//! vertical pass 16 in u32, and the result is rounded half up. Borders reflect
//! without repeating the edge pixel (OpenCV's BORDER_REFLECT_101).

use auv_msgs::dispatched;

/// A quantised 1-D Gaussian kernel.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianKernel {
    /// Q8 taps, odd count, summing to 256.
    taps: Vec<u16>,
    /// The taps the passes use: divided by their common factor when it is 16 or more
    /// (binomial kernels, OpenCV's fixed tables up to size 5), so both passes fit in
    /// u16 (twice the lanes of u32) with the same result; and the fraction bits the
    /// vertical sum then has.
    pass_taps: Vec<u16>,
    wide_taps: Vec<u32>,
    narrow: bool,
    shift: u32,
}

impl GaussianKernel {
    /// The kernel of `ksize` taps (odd, at least 1) and standard deviation `sigma`
    /// px; `sigma <= 0` derives it from the size as OpenCV does,
    /// 0.3 ((ksize - 1) / 2 - 1) + 0.8, and sizes up to 9 then use OpenCV's fixed
    /// binomial tables.
    pub fn new(ksize: usize, sigma: f64) -> GaussianKernel {
        assert!(!ksize.is_multiple_of(2), "Gaussian kernel size must be odd");
        let fixed: Option<&[f64]> = match ksize {
            1 => Some(&[1.0]),
            3 => Some(&[0.25, 0.5, 0.25]),
            5 => Some(&[0.0625, 0.25, 0.375, 0.25, 0.0625]),
            7 => Some(&[
                0.03125, 0.109375, 0.21875, 0.28125, 0.21875, 0.109375, 0.03125,
            ]),
            9 => Some(&[
                1.0 / 256.0,
                8.0 / 256.0,
                28.0 / 256.0,
                56.0 / 256.0,
                70.0 / 256.0,
                56.0 / 256.0,
                28.0 / 256.0,
                8.0 / 256.0,
                1.0 / 256.0,
            ]),
            _ => None,
        };
        let weights: Vec<f64> = match fixed {
            Some(table) if sigma <= 0.0 => table.to_vec(),
            _ => {
                let sigma = if sigma > 0.0 {
                    sigma
                } else {
                    0.3 * ((ksize as f64 - 1.0) * 0.5 - 1.0) + 0.8
                };
                let r = (ksize / 2) as f64;
                let w: Vec<f64> = (0..ksize)
                    .map(|i| (-((i as f64 - r).powi(2)) / (2.0 * sigma * sigma)).exp())
                    .collect();
                let sum: f64 = w.iter().sum();
                w.into_iter().map(|x| x / sum).collect()
            }
        };
        let mut taps: Vec<u16> = weights.iter().map(|w| (w * 256.0).round() as u16).collect();
        // Put the rounding residue on the centre tap so the kernel keeps unit gain.
        let sum: i32 = taps.iter().map(|&t| i32::from(t)).sum();
        let centre = ksize / 2;
        taps[centre] = (i32::from(taps[centre]) + 256 - sum) as u16;
        let factor = taps.iter().fold(256u16, |g, &t| gcd(g, t));
        let narrow = factor >= 16;
        let (pass_taps, shift): (Vec<u16>, u32) = if narrow {
            let bits = factor.trailing_zeros();
            (taps.iter().map(|t| t / factor).collect(), 16 - 2 * bits)
        } else {
            (taps.clone(), 16)
        };
        GaussianKernel {
            wide_taps: pass_taps.iter().map(|&t| u32::from(t)).collect(),
            taps,
            pass_taps,
            narrow,
            shift,
        }
    }

    /// Half-width, px.
    pub fn radius(&self) -> usize {
        self.taps.len() / 2
    }
}

/// Reflect-101 index into [0, n).
#[inline]
fn reflect(i: isize, n: usize) -> usize {
    let n = n as isize;
    if n == 1 {
        return 0;
    }
    let period = 2 * (n - 1);
    let mut i = i.rem_euclid(period);
    if i >= n {
        i = period - i;
    }
    i as usize
}

/// Reusable buffers of the blur.
#[derive(Debug, Default)]
pub struct BlurScratch {
    padded: Vec<u8>,
    /// Horizontal pass result of every row, fixed point.
    rows: Vec<u16>,
    /// One row of vertical sums, for divided binomial taps and for any kernel.
    narrow: Vec<u16>,
    wide: Vec<u32>,
}

/// Blurs the `width` x `height` grey image `src` into `dst` (resized).
pub fn gaussian_blur(
    kernel: &GaussianKernel,
    src: &[u8],
    width: usize,
    height: usize,
    dst: &mut Vec<u8>,
    scratch: &mut BlurScratch,
) {
    assert_eq!(src.len(), width * height, "image size");
    dst.resize(width * height, 0);
    blur_dispatched(kernel, src, width, height, dst, scratch);
}

dispatched! {
    fn blur_dispatched(
        kernel: &GaussianKernel,
        src: &[u8],
        width: usize,
        height: usize,
        dst: &mut [u8],
        scratch: &mut BlurScratch,
    ) => blur_impl
}

#[inline(always)]
fn blur_impl(
    kernel: &GaussianKernel,
    src: &[u8],
    width: usize,
    height: usize,
    dst: &mut [u8],
    scratch: &mut BlurScratch,
) {
    let (taps, shift) = (&kernel.pass_taps[..], kernel.shift);
    let r = kernel.radius();
    scratch.padded.resize(width + 2 * r, 0);
    scratch.rows.resize(width * height, 0);
    for (row, out) in src
        .chunks_exact(width)
        .zip(scratch.rows.chunks_exact_mut(width))
    {
        horizontal(taps, row, &mut scratch.padded, out);
    }
    if kernel.narrow {
        scratch.narrow.resize(width, 0);
        vertical(taps, &scratch.rows, height, shift, &mut scratch.narrow, dst);
    } else {
        scratch.wide.resize(width, 0);
        let taps = &kernel.wide_taps[..];
        vertical(taps, &scratch.rows, height, shift, &mut scratch.wide, dst);
    }
}

fn gcd(a: u16, b: u16) -> u16 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// A vertical-pass accumulator: u16 for divided binomial taps, u32 for any kernel.
trait Accumulator:
    Copy
    + From<u16>
    + std::ops::Mul<Output = Self>
    + std::ops::AddAssign
    + std::ops::Shr<u32, Output = Self>
{
    fn to_u8(self) -> u8;
}

macro_rules! accumulator {
    ($($t:ty),*) => {$(
        impl Accumulator for $t {
            #[inline(always)]
            fn to_u8(self) -> u8 {
                self as u8
            }
        }
    )*};
}
accumulator!(u16, u32);

/// The vertical pass over the horizontal results `rows` (`height` rows): for each
/// output row, accumulate tap by tap, round half up and drop `shift` fraction bits.
#[inline(always)]
fn vertical<A: Accumulator>(
    taps: &[A],
    rows: &[u16],
    height: usize,
    shift: u32,
    acc: &mut [A],
    dst: &mut [u8],
) {
    let width = acc.len();
    let r = taps.len() / 2;
    let round = A::from(1u16 << (shift - 1));
    for (y, out) in dst.chunks_exact_mut(width).enumerate() {
        acc.fill(round);
        for (k, &w) in taps.iter().enumerate() {
            let sy = reflect(y as isize + k as isize - r as isize, height);
            let row = &rows[sy * width..(sy + 1) * width];
            for (a, &v) in acc.iter_mut().zip(row) {
                *a += w * A::from(v);
            }
        }
        for (o, &a) in out.iter_mut().zip(acc.iter()) {
            *o = (a >> shift).to_u8();
        }
    }
}

/// One row's horizontal pass: pad by reflection, then accumulate tap by tap so the
/// inner loop is a straight multiply-add over the row.
#[inline(always)]
fn horizontal(taps: &[u16], row: &[u8], padded: &mut [u8], out: &mut [u16]) {
    let (n, r) = (row.len(), taps.len() / 2);
    padded[r..r + n].copy_from_slice(row);
    for i in 0..r {
        padded[r - 1 - i] = row[reflect(-(i as isize) - 1, n)];
        padded[r + n + i] = row[reflect((n + i) as isize, n)];
    }
    out.fill(0);
    for (k, &w) in taps.iter().enumerate() {
        for (o, &p) in out.iter_mut().zip(&padded[k..k + n]) {
            *o += w * u16::from(p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_sum_to_one_and_match_opencv_tables() {
        assert_eq!(GaussianKernel::new(5, 0.0).taps, [16, 64, 96, 64, 16]);
        assert_eq!(GaussianKernel::new(3, 0.0).taps, [64, 128, 64]);
        for (k, s) in [(9, 0.0), (5, 1.4), (11, 2.0), (1, 0.0)] {
            let g = GaussianKernel::new(k, s);
            assert_eq!(g.taps.iter().map(|&t| u32::from(t)).sum::<u32>(), 256);
            assert_eq!(g.taps.len(), k);
        }
    }

    #[test]
    fn reflect_101() {
        let got: Vec<usize> = (-3..8).map(|i| reflect(i, 5)).collect();
        assert_eq!(got, [3, 2, 1, 0, 1, 2, 3, 4, 3, 2, 1]);
        assert_eq!(reflect(-2, 1), 0);
    }

    /// Direct 2-D convolution with the same fixed point, as a reference.
    fn naive(k: &GaussianKernel, src: &[u8], w: usize, h: usize) -> Vec<u8> {
        let r = k.radius() as isize;
        let mut out = vec![0u8; w * h];
        for y in 0..h {
            for x in 0..w {
                let mut acc = 1u32 << 15;
                for (j, &wy) in k.taps.iter().enumerate() {
                    let sy = reflect(y as isize + j as isize - r, h);
                    let mut row = 0u32;
                    for (i, &wx) in k.taps.iter().enumerate() {
                        let sx = reflect(x as isize + i as isize - r, w);
                        row += u32::from(wx) * u32::from(src[sy * w + sx]);
                    }
                    acc += u32::from(wy) * row;
                }
                out[y * w + x] = (acc >> 16) as u8;
            }
        }
        out
    }

    #[test]
    fn separable_pass_equals_direct_convolution() {
        for (w, h, k) in [(17, 9, 5), (3, 4, 5), (2, 2, 3), (33, 20, 9), (1, 6, 3)] {
            let src: Vec<u8> = (0..w * h).map(|i| ((i * 97 + i / 7) % 256) as u8).collect();
            let kernel = GaussianKernel::new(k, 0.0);
            let mut out = Vec::new();
            gaussian_blur(&kernel, &src, w, h, &mut out, &mut BlurScratch::default());
            assert_eq!(out, naive(&kernel, &src, w, h), "{w}x{h} k{k}");
        }
        // A flat image stays flat.
        let mut out = Vec::new();
        let kernel = GaussianKernel::new(5, 0.0);
        gaussian_blur(
            &kernel,
            &[200; 64],
            8,
            8,
            &mut out,
            &mut BlurScratch::default(),
        );
        assert!(out.iter().all(|&v| v == 200));
    }
}
