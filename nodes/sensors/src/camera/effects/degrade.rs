//! What happens to a frame between the sensor and the pipeline on a real vehicle: a
//! camera of lower resolution than the stream (its frame scaled up to the stream's
//! size), chroma subsampling (video links and most JPEG writers keep colour at half
//! the resolution of brightness) and JPEG compression on the camera's link or in its
//! recorder. Applied to the finished rgb8 frame, after the sensor's noise, as the
//! hardware does.

use super::super::appearance::{Chroma, Degradation};
use image::ImageDecoder;
use image::codecs::jpeg::{JpegDecoder, JpegEncoder};

/// Largest side a JPEG frame can have (the format's 16-bit dimensions).
pub(in super::super) const JPEG_MAX_PX: u32 = 65_535;

/// One appearance's degradation, with its scratch buffers.
pub(in super::super) struct Degrade {
    /// The camera's own size, when smaller than the stream's (px).
    small: Option<(usize, usize)>,
    chroma: Chroma,
    quality: u8,
    /// The frame at the camera's own size, rgb8.
    small_frame: Vec<u8>,
    /// The compressed frame.
    jpeg: Vec<u8>,
}

impl Degrade {
    /// The degradation of `d` for frames of `width` x `height` px.
    pub fn new(d: &Degradation, width: u32, height: u32) -> Degrade {
        let (w, h) = (width as usize, height as usize);
        let size = |n: usize| ((n as f64 * d.resolution_scale).round() as usize).clamp(1, n);
        let small = (size(w), size(h));
        Degrade {
            small: (small != (w, h)).then_some(small),
            chroma: d.chroma_subsampling,
            quality: d.jpeg_quality,
            small_frame: Vec::new(),
            jpeg: Vec::new(),
        }
    }

    /// Degrades `frame` (rgb8, `width` x `height`, row-major) in place.
    pub fn apply(&mut self, frame: &mut [u8], width: u32, height: u32) {
        let (w, h) = (width as usize, height as usize);
        if let Some((sw, sh)) = self.small {
            self.small_frame.resize(sw * sh * 3, 0);
            area_down(frame, w, h, &mut self.small_frame, sw, sh);
            bilinear_up(&self.small_frame, sw, sh, frame, w, h);
        }
        match self.chroma {
            Chroma::Full => {}
            Chroma::Half => subsample_chroma(frame, w, h, 1),
            Chroma::Quarter => subsample_chroma(frame, w, h, 2),
        }
        if self.quality > 0 {
            self.jpeg.clear();
            // The image crate's encoder keeps full chroma (4:4:4, whatever its doc
            // says); the subsampling is `chroma_subsampling`'s, above.
            JpegEncoder::new_with_quality(&mut self.jpeg, self.quality)
                .encode(frame, width, height, image::ExtendedColorType::Rgb8)
                .expect("an rgb8 frame within JPEG's size limit (checked by the renderer)");
            JpegDecoder::new(std::io::Cursor::new(&self.jpeg))
                .and_then(|d| d.read_image(frame))
                .expect("the JPEG this encoder just wrote");
        }
    }
}

/// The mean of the source pixels each destination pixel covers (their index
/// ranges `[i w / sw, (i + 1) w / sw)`), as a sensor of fewer, larger pixels sees.
fn area_down(src: &[u8], w: usize, h: usize, dst: &mut [u8], sw: usize, sh: usize) {
    for j in 0..sh {
        let (y0, y1) = (j * h / sh, ((j + 1) * h / sh).max(j * h / sh + 1));
        for i in 0..sw {
            let (x0, x1) = (i * w / sw, ((i + 1) * w / sw).max(i * w / sw + 1));
            let mut sum = [0u32; 3];
            for y in y0..y1 {
                for px in src[(y * w + x0) * 3..(y * w + x1) * 3].chunks_exact(3) {
                    sum.iter_mut()
                        .zip(px)
                        .for_each(|(s, &v)| *s += u32::from(v));
                }
            }
            // A multiply, not a division per channel (that was most of this pass).
            let inv_n = 1.0 / ((y1 - y0) * (x1 - x0)) as f32;
            let out = &mut dst[(j * sw + i) * 3..(j * sw + i) * 3 + 3];
            out.iter_mut()
                .zip(sum)
                .for_each(|(o, s)| *o = to_u8(s as f32 * inv_n));
        }
    }
}

/// Colour at half the horizontal resolution (`rows` 1: 4:2:2) or half of both
/// (`rows` 2: 4:2:0): each block of 2 x `rows` pixels keeps its own brightness (JPEG's
/// full-range BT.601 Y) and shares the block's mean Cb and Cr, as a decoder that
/// replicates the chroma samples shows it.
fn subsample_chroma(frame: &mut [u8], w: usize, h: usize, rows: usize) {
    let stride = 3 * w;
    for y0 in (0..h).step_by(rows) {
        let y1 = (y0 + rows).min(h);
        for x0 in (0..w).step_by(2) {
            let x1 = (x0 + 2).min(w);
            let span = |y: usize| y * stride + 3 * x0..y * stride + 3 * x1;
            let (mut cb, mut cr) = (0.0f32, 0.0f32);
            for y in y0..y1 {
                for p in frame[span(y)].chunks_exact(3) {
                    let [r, g, b] = [0, 1, 2].map(|c| f32::from(p[c]));
                    cb += -0.168_736 * r - 0.331_264 * g + 0.5 * b;
                    cr += 0.5 * r - 0.418_688 * g - 0.081_312 * b;
                }
            }
            let n = ((y1 - y0) * (x1 - x0)) as f32;
            let (cb, cr) = (cb / n, cr / n);
            for y in y0..y1 {
                for p in frame[span(y)].chunks_exact_mut(3) {
                    let luma =
                        0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2]);
                    p[0] = to_u8(luma + 1.402 * cr);
                    p[1] = to_u8(luma - 0.344_136 * cb - 0.714_136 * cr);
                    p[2] = to_u8(luma + 1.772 * cb);
                }
            }
        }
    }
}

/// `v` rounded half up and saturated to [0, 255]: `f32::round` is a libm call per
/// channel on the baseline x86-64 target, most of these passes' time.
#[inline(always)]
fn to_u8(v: f32) -> u8 {
    (v + 0.5) as u8
}

/// Source position and weight of the next sample for each destination index, pixel
/// centres aligned (OpenCV's INTER_LINEAR convention), clamped at the borders.
fn taps(n_dst: usize, n_src: usize) -> Vec<(usize, usize, f32)> {
    let scale = n_src as f32 / n_dst as f32;
    (0..n_dst)
        .map(|i| {
            let x = ((i as f32 + 0.5) * scale - 0.5).clamp(0.0, (n_src - 1) as f32);
            let x0 = x.floor() as usize;
            (x0, (x0 + 1).min(n_src - 1), x - x0 as f32)
        })
        .collect()
}

/// Bilinear interpolation of `src` (sw x sh) up to `dst` (w x h).
fn bilinear_up(src: &[u8], sw: usize, sh: usize, dst: &mut [u8], w: usize, h: usize) {
    let (xs, ys) = (taps(w, sw), taps(h, sh));
    let src_row = |y: usize| &src[y * sw * 3..(y + 1) * sw * 3];
    for (row, &(y0, y1, fy)) in dst.chunks_exact_mut(3 * w).zip(&ys) {
        let (r0, r1) = (src_row(y0), src_row(y1));
        for (px, &(x0, x1, fx)) in row.chunks_exact_mut(3).zip(&xs) {
            let (a, b) = (&r0[3 * x0..3 * x0 + 3], &r0[3 * x1..3 * x1 + 3]);
            let (c, d) = (&r1[3 * x0..3 * x0 + 3], &r1[3 * x1..3 * x1 + 3]);
            for k in 0..3 {
                let lerp = |p: u8, q: u8| f32::from(p) + (f32::from(q) - f32::from(p)) * fx;
                let (top, bottom) = (lerp(a[k], b[k]), lerp(c[k], d[k]));
                px[k] = to_u8(top + (bottom - top) * fy);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn degradation(resolution_scale: f64, chroma: Chroma, jpeg_quality: u8) -> Degradation {
        Degradation {
            resolution_scale,
            chroma_subsampling: chroma,
            jpeg_quality,
        }
    }

    fn mean_abs_diff(a: &[u8], b: &[u8]) -> f64 {
        let sum: u64 = a
            .iter()
            .zip(b)
            .map(|(x, y)| u64::from(x.abs_diff(*y)))
            .sum();
        sum as f64 / a.len() as f64
    }

    #[test]
    fn none_leaves_the_frame_alone() {
        let frame: Vec<u8> = (0..64 * 48 * 3).map(|i| (i * 37 % 251) as u8).collect();
        let mut out = frame.clone();
        Degrade::new(&Degradation::default(), 64, 48).apply(&mut out, 64, 48);
        assert_eq!(out, frame);
    }

    #[test]
    fn a_low_resolution_camera_loses_the_fine_detail_and_keeps_the_coarse() {
        // Left half a one-pixel checkerboard, right half a flat grey.
        let (w, h) = (64, 48);
        let frame: Vec<u8> = (0..w * h)
            .flat_map(|k| {
                let (x, y) = (k % w, k / w);
                let v = if x < w / 2 {
                    255 * ((x + y) % 2) as u8
                } else {
                    90
                };
                [v; 3]
            })
            .collect();
        let mut out = frame.clone();
        Degrade::new(&degradation(0.25, Chroma::Full, 0), w as u32, h as u32)
            .apply(&mut out, w as u32, h as u32);
        assert_eq!(out.len(), frame.len());
        let at = |x: usize, y: usize| out[(y * w + x) * 3];
        for y in 4..h - 4 {
            // The checkerboard averages to mid grey, the flat half stays flat.
            assert!((i32::from(at(8, y)) - 128).abs() <= 2, "{}", at(8, y));
            assert!((i32::from(at(9, y)) - 128).abs() <= 2, "{}", at(9, y));
            assert_eq!(at(56, y), 90);
        }
    }

    /// A smooth gradient below, one-pixel columns alternating red and blue above;
    /// the mean absolute error of each half after `d`.
    fn errors(d: &Degradation) -> (f64, f64) {
        let (w, h) = (96usize, 64usize);
        let frame: Vec<u8> = (0..w * h)
            .flat_map(|k| {
                let (x, y) = (k % w, k / w);
                let g = (x * 2 + y) as u8;
                if y >= h / 2 {
                    [g, g / 2 + 30, 120]
                } else if x % 2 == 0 {
                    [200, 40, g]
                } else {
                    [40, 40, 200]
                }
            })
            .collect();
        let mut out = frame.clone();
        Degrade::new(d, w as u32, h as u32).apply(&mut out, w as u32, h as u32);
        let split = w * h / 2 * 3;
        (
            mean_abs_diff(&out[..split], &frame[..split]),
            mean_abs_diff(&out[split..], &frame[split..]),
        )
    }

    #[test]
    fn chroma_subsampling_blurs_colour_detail_and_keeps_brightness() {
        for chroma in [Chroma::Half, Chroma::Quarter] {
            let (stripes, smooth) = errors(&degradation(1.0, chroma, 0));
            assert!(stripes > 40.0, "{chroma:?}: {stripes}");
            assert!(smooth < 1.0, "{chroma:?}: {smooth}");
        }
        // The columns' brightness survives: only their colour is shared.
        let (w, h) = (4usize, 2usize);
        let mut frame: Vec<u8> = (0..w * h)
            .flat_map(|k| {
                if k % 2 == 0 {
                    [200, 40, 60]
                } else {
                    [40, 40, 200]
                }
            })
            .collect();
        let luma =
            |p: &[u8]| 0.299 * f32::from(p[0]) + 0.587 * f32::from(p[1]) + 0.114 * f32::from(p[2]);
        let before: Vec<f32> = frame.chunks(3).map(luma).collect();
        subsample_chroma(&mut frame, w, h, 2);
        for (p, b) in frame.chunks(3).zip(before) {
            assert!((luma(p) - b).abs() < 1.5, "{p:?} {b}");
        }
    }

    #[test]
    fn jpeg_keeps_a_smooth_frame_and_loses_more_at_low_quality() {
        let (stripes_high, smooth_high) = errors(&degradation(1.0, Chroma::Full, 95));
        let (stripes_low, smooth_low) = errors(&degradation(1.0, Chroma::Full, 10));
        assert!(
            smooth_high < 2.0 && smooth_low < 8.0,
            "{smooth_high} {smooth_low}"
        );
        assert!(stripes_high < 10.0, "{stripes_high}");
        assert!(
            stripes_low > 2.0 * stripes_high,
            "{stripes_low} {stripes_high}"
        );
    }
}
