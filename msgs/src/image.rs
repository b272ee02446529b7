//! Checked access to the pixels of a `sensor_msgs/Image`, and its conversion to 8-bit
//! grey: the one place the reward's Hough extraction and the policy's camera encoder
//! read camera frames, so both accept and refuse exactly the same images.

use crate::sensor_msgs::Image;
use thiserror::Error;

/// Why an image's bytes cannot be read as pixels.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ImageError {
    #[error("unsupported image encoding {0:?} (expected rgb8, bgr8, rgba8, bgra8 or mono8)")]
    UnsupportedEncoding(String),
    #[error("image is empty ({width}x{height})")]
    Empty { width: u32, height: u32 },
    #[error("image step {step} B is smaller than width {width} x {channels} B per pixel")]
    StepTooSmall {
        step: u32,
        width: u32,
        channels: usize,
    },
    #[error("image data has {len} B, {height} rows of step {step} B need {needed} B")]
    Truncated {
        len: usize,
        height: u32,
        step: u32,
        needed: usize,
    },
}

/// The 8-bit pixel layouts accepted (ROS `sensor_msgs/image_encodings` names).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Rgb8,
    Bgr8,
    Rgba8,
    Bgra8,
    Mono8,
}

impl Encoding {
    /// Parses a ROS encoding name.
    pub fn parse(name: &str) -> Result<Encoding, ImageError> {
        Ok(match name {
            "rgb8" => Encoding::Rgb8,
            "bgr8" => Encoding::Bgr8,
            "rgba8" => Encoding::Rgba8,
            "bgra8" => Encoding::Bgra8,
            "mono8" | "8UC1" => Encoding::Mono8,
            other => return Err(ImageError::UnsupportedEncoding(other.to_owned())),
        })
    }

    /// Bytes per pixel.
    pub fn channels(self) -> usize {
        match self {
            Encoding::Mono8 => 1,
            Encoding::Rgb8 | Encoding::Bgr8 => 3,
            Encoding::Rgba8 | Encoding::Bgra8 => 4,
        }
    }

    /// Byte offsets of red, green and blue in a pixel (all 0 for grey).
    fn rgb_offsets(self) -> [usize; 3] {
        match self {
            Encoding::Mono8 => [0, 0, 0],
            Encoding::Rgb8 | Encoding::Rgba8 => [0, 1, 2],
            Encoding::Bgr8 | Encoding::Bgra8 => [2, 1, 0],
        }
    }
}

/// A validated view of packed 8-bit rows: every row of `step` bytes is present and
/// holds at least `width` pixels.
#[derive(Debug, Clone, Copy)]
pub struct ImageView<'a> {
    pub width: usize,
    pub height: usize,
    pub step: usize,
    pub encoding: Encoding,
    data: &'a [u8],
}

impl<'a> ImageView<'a> {
    /// Checks an Image message's geometry against its bytes.
    pub fn of(image: &'a Image) -> Result<ImageView<'a>, ImageError> {
        ImageView::new(
            &image.encoding,
            image.width,
            image.height,
            image.step,
            &image.data,
        )
    }

    /// Checks packed rows described by a ROS encoding name, size in px and row step
    /// in bytes. Bytes after the last full row are ignored.
    pub fn new(
        encoding: &str,
        width: u32,
        height: u32,
        step: u32,
        data: &'a [u8],
    ) -> Result<ImageView<'a>, ImageError> {
        let encoding = Encoding::parse(encoding)?;
        if width == 0 || height == 0 {
            return Err(ImageError::Empty { width, height });
        }
        let channels = encoding.channels();
        if (step as usize) < width as usize * channels {
            return Err(ImageError::StepTooSmall {
                step,
                width,
                channels,
            });
        }
        // The last row needs only its pixels, not its padding.
        let needed = (height as usize - 1) * step as usize + width as usize * channels;
        if data.len() < needed {
            return Err(ImageError::Truncated {
                len: data.len(),
                height,
                step,
                needed,
            });
        }
        Ok(ImageView {
            width: width as usize,
            height: height as usize,
            step: step as usize,
            encoding,
            data,
        })
    }

    /// The pixel bytes of row `y` (exactly `width * channels` long).
    pub fn row(&self, y: usize) -> &'a [u8] {
        let start = y * self.step;
        &self.data[start..start + self.width * self.encoding.channels()]
    }

    /// Packed RGB (width * height * 3 bytes, row-major), for display; grey is
    /// repeated in all three channels and alpha dropped.
    pub fn to_rgb(&self) -> Vec<u8> {
        let channels = self.encoding.channels();
        let offsets = self.encoding.rgb_offsets();
        let mut out = Vec::with_capacity(self.width * self.height * 3);
        for y in 0..self.height {
            for px in self.row(y).chunks_exact(channels) {
                out.extend(offsets.iter().map(|&o| px[o]));
            }
        }
        out
    }

    /// Converts to three 8-bit opponent-colour planes (each resized to width *
    /// height, row-major): red against green `128 + r - g`, yellow against blue
    /// `128 + (r + g) / 2 - b` (both clamped to 0-255, division rounding down) and
    /// brightness `(r + g + b) / 3`. A pipe whose brightness matches the seabed's
    /// (rust on dark weed, a yellow coating under green water) still differs in
    /// one of the colour planes. Grey images give flat colour planes (128).
    pub fn to_opponent(&self, planes: &mut [Vec<u8>; 3]) {
        for plane in planes.iter_mut() {
            plane.resize(self.width * self.height, 0);
        }
        let channels = self.encoding.channels();
        let offsets = self.encoding.rgb_offsets();
        let [rg, yb, bright] = planes;
        // Blocks of a row's channels apart first (on the stack), so the arithmetic
        // runs over plain byte arrays and vectorises.
        const BLOCK: usize = 64;
        for y in 0..self.height {
            let src = self.row(y);
            let start = y * self.width;
            for (k, pixels) in src.chunks(BLOCK * channels).enumerate() {
                let n = pixels.len() / channels;
                let mut split = [[0u8; BLOCK]; 3];
                for (channel, &offset) in split.iter_mut().zip(&offsets) {
                    for (d, px) in channel.iter_mut().zip(pixels.chunks_exact(channels)) {
                        *d = px[offset];
                    }
                }
                let range = start + k * BLOCK..start + k * BLOCK + n;
                let [r, g, b] = &split;
                let outs = rg[range.clone()]
                    .iter_mut()
                    .zip(&mut yb[range.clone()])
                    .zip(&mut bright[range]);
                for ((((o1, o2), o3), &r), (&g, &b)) in outs.zip(r).zip(g.iter().zip(b)) {
                    let (r, g, b) = (i16::from(r), i16::from(g), i16::from(b));
                    *o1 = (128 + r - g).clamp(0, 255) as u8;
                    *o2 = (128 + ((r + g) >> 1) - b).clamp(0, 255) as u8;
                    *o3 = ((r + g + b) / 3) as u8;
                }
            }
        }
    }

    /// Converts to 8-bit grey into `out` (resized to width * height, row-major) as
    /// the weighted sum of red, green and blue (mono8 is copied as it is).
    pub fn to_grey(&self, weights: &GreyWeights, out: &mut Vec<u8>) {
        out.resize(self.width * self.height, 0);
        // The weights in the pixel's byte order, so the inner loop has fixed offsets
        // and a fixed stride and vectorises.
        let [r, g, b] = self.encoding.rgb_offsets();
        let mut ordered = [0u32; 3];
        for (offset, w) in [r, g, b].into_iter().zip(weights.0) {
            ordered[offset] = w;
        }
        let one_channel = ordered.iter().position(|&w| w == 1 << GreyWeights::SHIFT);
        match (self.encoding.channels(), one_channel) {
            (3, Some(k)) => self.pick::<3>(k, out),
            (4, Some(k)) => self.pick::<4>(k, out),
            (3, None) => self.convert::<3>(ordered, out),
            (4, None) => self.convert::<4>(ordered, out),
            (_, _) => {
                for (y, dst) in out.chunks_exact_mut(self.width).enumerate() {
                    dst.copy_from_slice(self.row(y));
                }
            }
        }
    }

    /// One channel as it is (a weight of 1): no arithmetic.
    fn pick<const C: usize>(&self, channel: usize, out: &mut [u8]) {
        for (y, dst) in out.chunks_exact_mut(self.width).enumerate() {
            for (d, px) in dst.iter_mut().zip(self.row(y).chunks_exact(C)) {
                *d = px[channel];
            }
        }
    }

    fn convert<const C: usize>(&self, w: [u32; 3], out: &mut [u8]) {
        for (y, dst) in out.chunks_exact_mut(self.width).enumerate() {
            let src = self.row(y);
            // The compiler does not vectorise the three-byte stride: 16 pixels at a time
            // by hand where the CPU has SSSE3 byte shuffles.
            #[cfg(target_arch = "x86_64")]
            let done = if C == 3 && std::is_x86_feature_detected!("ssse3") {
                // SAFETY: SSSE3 was just detected.
                unsafe { sse::grey_rgb(src, dst, w) }
            } else {
                0
            };
            #[cfg(not(target_arch = "x86_64"))]
            let done = 0;
            for (d, px) in dst[done..].iter_mut().zip(src[done * C..].chunks_exact(C)) {
                let v = w[0] * u32::from(px[0]) + w[1] * u32::from(px[1]) + w[2] * u32::from(px[2]);
                *d = GreyWeights::descale(v);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod sse {
    use std::arch::x86_64::*;

    /// Shuffle control picking bytes `from..` with stride 3 into lanes `lanes`,
    /// zeroing every other lane.
    const fn picks(first_lane: usize, last_lane: usize, from: usize) -> [i8; 16] {
        let mut m = [-1i8; 16];
        let mut lane = first_lane;
        while lane <= last_lane {
            m[lane] = (from + 3 * (lane - first_lane)) as i8;
            lane += 1;
        }
        m
    }

    /// For byte k of a pixel (0, 1, 2): the shuffles of the three 16-byte loads
    /// holding 16 pixels that gather that byte of every pixel in order.
    const MASKS: [[[i8; 16]; 3]; 3] = [
        [picks(0, 5, 0), picks(6, 10, 2), picks(11, 15, 1)],
        [picks(0, 4, 1), picks(5, 10, 0), picks(11, 15, 2)],
        [picks(0, 4, 2), picks(5, 9, 1), picks(10, 15, 0)],
    ];

    #[inline(always)]
    unsafe fn load(m: &[i8; 16]) -> __m128i {
        unsafe { _mm_loadu_si128(m.as_ptr().cast()) }
    }

    /// Converts whole blocks of 16 packed 3-byte pixels of `src` into `dst` with the
    /// Q15 weights `w` (byte order), exactly as the scalar formula; returns the
    /// number of pixels done.
    #[target_feature(enable = "ssse3")]
    pub(super) unsafe fn grey_rgb(src: &[u8], dst: &mut [u8], w: [u32; 3]) -> usize {
        let blocks = dst.len() / 16;
        // (w0, w1) pairs and (w2, 16384) pairs for _mm_madd_epi16; every weight is
        // below 2^15 here (a weight of exactly 2^15 takes the single-channel path).
        let w01 = _mm_set1_epi32(((w[1] as i32) << 16) | w[0] as i32);
        let w2r = _mm_set1_epi32((16384 << 16) | w[2] as i32);
        let ones = _mm_set1_epi16(1);
        let zero = _mm_setzero_si128();
        for k in 0..blocks {
            let p = &src[48 * k..48 * k + 48];
            // SAFETY: p holds 48 bytes; unaligned loads.
            let (a, b, c) = unsafe {
                (
                    _mm_loadu_si128(p.as_ptr().cast()),
                    _mm_loadu_si128(p.as_ptr().add(16).cast()),
                    _mm_loadu_si128(p.as_ptr().add(32).cast()),
                )
            };
            let gather = |m: &[[i8; 16]; 3]| unsafe {
                _mm_or_si128(
                    _mm_or_si128(
                        _mm_shuffle_epi8(a, load(&m[0])),
                        _mm_shuffle_epi8(b, load(&m[1])),
                    ),
                    _mm_shuffle_epi8(c, load(&m[2])),
                )
            };
            let (c0, c1, c2) = (gather(&MASKS[0]), gather(&MASKS[1]), gather(&MASKS[2]));
            let half = |lo: bool| {
                let widen = |x| {
                    if lo {
                        _mm_unpacklo_epi8(x, zero)
                    } else {
                        _mm_unpackhi_epi8(x, zero)
                    }
                };
                let (x0, x1, x2) = (widen(c0), widen(c1), widen(c2));
                let quarter = |first: bool| {
                    let (p01, p2) = if first {
                        (_mm_unpacklo_epi16(x0, x1), _mm_unpacklo_epi16(x2, ones))
                    } else {
                        (_mm_unpackhi_epi16(x0, x1), _mm_unpackhi_epi16(x2, ones))
                    };
                    let sum = _mm_add_epi32(_mm_madd_epi16(p01, w01), _mm_madd_epi16(p2, w2r));
                    _mm_srli_epi32::<15>(sum)
                };
                _mm_packs_epi32(quarter(true), quarter(false))
            };
            let grey = _mm_packus_epi16(half(true), half(false));
            // SAFETY: dst holds 16 bytes at 16 k.
            unsafe { _mm_storeu_si128(dst.as_mut_ptr().add(16 * k).cast(), grey) };
        }
        16 * blocks
    }
}

/// Weights of red, green and blue in a grey conversion, in 15-bit fixed point
/// summing to 2^15 (so no sum overflows a byte), rounded half up, as OpenCV 4's
/// `RGB2Gray<uchar>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GreyWeights([u32; 3]);

/// A grey weight triple that is not a convex combination.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("grey weights {0:?} must be finite, >= 0 and sum to 1")]
pub struct GreyWeightsError(pub [f64; 3]);

impl GreyWeights {
    const SHIFT: u32 = 15;

    /// ITU-R BT.601 luma, OpenCV's `COLOR_RGB2GRAY` bit for bit: 9798, 19235, 3735.
    pub const LUMA: GreyWeights = GreyWeights([9798, 19235, 3735]);

    /// Weights for red, green and blue (each >= 0, summing to 1 within 1e-6),
    /// quantised with the rounding residue on blue (which reproduces [`Self::LUMA`]
    /// from 0.299, 0.587, 0.114).
    pub fn new(rgb: [f64; 3]) -> Result<GreyWeights, GreyWeightsError> {
        let valid = rgb.iter().all(|w| w.is_finite() && *w >= 0.0)
            && (rgb.iter().sum::<f64>() - 1.0).abs() <= 1e-6;
        if !valid {
            return Err(GreyWeightsError(rgb));
        }
        let one = 1i64 << Self::SHIFT;
        let q = rgb.map(|w| (w * one as f64).round() as i64);
        let blue = (one - q[0] - q[1]).max(0);
        let red = q[0].min(one);
        Ok(GreyWeights([
            red as u32,
            (one - red - blue) as u32,
            blue as u32,
        ]))
    }

    #[cfg(test)]
    fn apply(&self, r: u8, g: u8, b: u8) -> u8 {
        let [wr, wg, wb] = self.0;
        Self::descale(wr * u32::from(r) + wg * u32::from(g) + wb * u32::from(b))
    }

    /// Rounds a weighted sum half up back to 8 bits.
    #[inline]
    fn descale(sum: u32) -> u8 {
        ((sum + (1 << (Self::SHIFT - 1))) >> Self::SHIFT) as u8
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_encoding_gives_the_same_grey() {
        // Two pixels: pure red and a mid grey-blue, each layout with one padding byte.
        let (rgb, grey_expected) = ([[255u8, 0, 0], [10, 120, 200]], [76u8, 96]);
        let luma = GreyWeights::LUMA;
        assert_eq!(luma.apply(255, 0, 0), 76);
        assert_eq!(luma.apply(10, 120, 200), 96);
        assert_eq!(GreyWeights::new([0.299, 0.587, 0.114]), Ok(luma));
        let blue = GreyWeights::new([0.0, 0.0, 1.0]).unwrap();
        assert_eq!((blue.apply(1, 2, 3), blue.apply(255, 255, 255)), (3, 255));
        assert!(GreyWeights::new([0.5, 0.6, 0.0]).is_err());
        assert!(GreyWeights::new([f64::NAN, 0.5, 0.5]).is_err());
        for (name, pixel) in [
            (
                "rgb8",
                &(|p: [u8; 3]| vec![p[0], p[1], p[2]]) as &dyn Fn([u8; 3]) -> Vec<u8>,
            ),
            ("bgr8", &|p: [u8; 3]| vec![p[2], p[1], p[0]]),
            ("rgba8", &|p: [u8; 3]| vec![p[0], p[1], p[2], 9]),
            ("bgra8", &|p: [u8; 3]| vec![p[2], p[1], p[0], 9]),
        ] {
            let mut data: Vec<u8> = rgb.iter().flat_map(|p| pixel(*p)).collect();
            data.push(0xee);
            let step = data.len() as u32;
            let view = ImageView::new(name, 2, 1, step, &data).expect(name);
            let mut out = Vec::new();
            view.to_grey(&luma, &mut out);
            assert_eq!(out, grey_expected, "{name}");
            // One channel alone is copied: blue of the two pixels.
            view.to_grey(&GreyWeights::new([0.0, 0.0, 1.0]).unwrap(), &mut out);
            assert_eq!(out, [0, 200], "{name}");
            assert_eq!(view.to_rgb(), [255, 0, 0, 10, 120, 200], "{name}");
        }
        // Whole SIMD blocks and a scalar tail give the scalar formula's bytes.
        let (w, h) = (37, 3);
        let data: Vec<u8> = (0..w * h * 3).map(|i| (i * 53 % 256) as u8).collect();
        for weights in [
            GreyWeights::LUMA,
            GreyWeights::new([0.5, 0.25, 0.25]).unwrap(),
        ] {
            for name in ["rgb8", "bgr8"] {
                let view = ImageView::new(name, w as u32, h as u32, 3 * w as u32, &data).unwrap();
                let mut out = Vec::new();
                view.to_grey(&weights, &mut out);
                let [r, g, b] = view.encoding.rgb_offsets();
                let expected: Vec<u8> = data
                    .chunks_exact(3)
                    .map(|p| weights.apply(p[r], p[g], p[b]))
                    .collect();
                assert_eq!(out, expected, "{name} {weights:?}");
            }
        }
        let mut out = Vec::new();
        ImageView::new("mono8", 3, 2, 4, &[1, 2, 3, 0, 4, 5, 6])
            .unwrap()
            .to_grey(&GreyWeights::LUMA, &mut out);
        assert_eq!(out, [1, 2, 3, 4, 5, 6]);
    }

    #[test]
    fn opponent_planes_in_every_encoding() {
        // Red, a rust brown, saturated blue and white.
        let rgb = [[255u8, 0, 0], [150, 80, 40], [0, 0, 255], [255, 255, 255]];
        let expected = [
            [255, 255, 85],
            [198, 203, 90],
            [128, 0, 85],
            [128, 128, 255],
        ];
        for (name, order) in [("rgb8", [0, 1, 2]), ("bgra8", [2, 1, 0])] {
            let channels = if name == "rgb8" { 3 } else { 4 };
            let data: Vec<u8> = rgb
                .iter()
                .flat_map(|p| {
                    let mut px = vec![p[order[0]], p[order[1]], p[order[2]]];
                    px.resize(channels, 7);
                    px
                })
                .collect();
            let view = ImageView::new(name, 2, 2, 2 * channels as u32, &data).unwrap();
            let mut planes = Default::default();
            view.to_opponent(&mut planes);
            for (k, e) in expected.iter().enumerate() {
                let got = [planes[0][k], planes[1][k], planes[2][k]];
                assert_eq!(got, *e, "{name} pixel {k}");
            }
        }
        let mut planes = Default::default();
        ImageView::new("mono8", 2, 1, 2, &[30, 200])
            .unwrap()
            .to_opponent(&mut planes);
        assert_eq!(planes, [vec![128, 128], vec![128, 128], vec![30, 200]]);
    }

    #[test]
    fn bad_geometry_is_named() {
        let data = [0u8; 20];
        assert_eq!(
            ImageView::new("rgb16", 2, 2, 12, &data).unwrap_err(),
            ImageError::UnsupportedEncoding("rgb16".into())
        );
        assert!(matches!(
            ImageView::new("rgb8", 0, 2, 6, &data),
            Err(ImageError::Empty { .. })
        ));
        let err = ImageView::new("rgb8", 4, 2, 6, &data).unwrap_err();
        assert_eq!(
            err.to_string(),
            "image step 6 B is smaller than width 4 x 3 B per pixel"
        );
        let err = ImageView::new("rgb8", 3, 3, 9, &data).unwrap_err();
        assert_eq!(
            err.to_string(),
            "image data has 20 B, 3 rows of step 9 B need 27 B"
        );
        // The last row may omit its padding.
        assert!(ImageView::new("rgb8", 3, 2, 10, &data[..19]).is_ok());
    }
}
