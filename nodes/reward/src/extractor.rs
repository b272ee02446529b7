//! The whole centre-line extraction of one frame (paper Fig. 5): grey (or three
//! opponent-colour planes), Gaussian blur, Canny, Hough, then the centre line from
//! the verified band or the paper's angle histogram. One `Extractor` per image
//! stream keeps every buffer and table, so a frame allocates nothing once the size
//! is known.

use crate::band::{BandParams, BandScratch, band_centre};
use crate::blur::{BlurScratch, GaussianKernel, gaussian_blur};
use crate::canny::{CannyScratch, CannyThresholds, Edges, canny};
use crate::centre_line::{CentreLine, CentreLineParams, centre_line};
use crate::hough::{Hough, HoughParams, Line};
use auv_msgs::image::{Encoding, GreyWeights, ImageView};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use thiserror::Error;

/// Tunable parameters of the extraction, as the node's `extractor.*` parameters and
/// the YAML `extractor:` section spell them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExtractorParams {
    /// Edges found in three opponent-colour planes (red against green, yellow
    /// against blue, brightness) and merged, instead of in the one grey frame of
    /// `grey_weights` (default true: pipes of every colour on every seabed, see
    /// docs/reward.md; false is the paper's grey frame).
    pub colour_edges: bool,
    /// Weights of red, green and blue in the grey frame the edges are found in
    /// without `colour_edges`, and in the frame the camera policy sees (default
    /// [0, 0, 1], the blue channel: a yellow pipe absorbs blue, so it stands out
    /// against blue-green water and seabed where luma hardly separates them;
    /// [0.299, 0.587, 0.114] is BT.601 luma, OpenCV's COLOR_RGB2GRAY).
    pub grey_weights: [f64; 3],
    /// Gaussian kernel size, px, odd (default 5).
    pub blur_ksize: usize,
    /// Gaussian sigma, px; 0 derives it from the size as OpenCV does (default 0,
    /// 1.1 px for size 5).
    pub blur_sigma: f64,
    /// Canny hysteresis thresholds on the Sobel L1 magnitude, 4x the grey step of an
    /// ideal edge (default 8 and 24, chosen with the band check on the looks'
    /// validation frames; 15 and 45 suit the paper's chain, see
    /// [`ExtractorParams::paper`]).
    pub canny_low: f64,
    pub canny_high: f64,
    /// Euclidean gradient magnitude instead of L1 (default false, as OpenCV).
    pub l2_gradient: bool,
    /// Hough resolution: rho in px (default 1), theta in degrees (default 1).
    pub hough_rho_px: f64,
    pub hough_theta_deg: f64,
    /// A Hough line needs more votes than this fraction of the image's shorter side
    /// (default 0.3), so the same setting works at every resolution.
    pub hough_threshold_fraction: f64,
    /// At most this many Hough lines are kept, strongest first (default 40).
    pub max_lines: usize,
    /// The centre line is the verified band between two lines (default true, see
    /// [`crate::band`]); false takes the paper's histogram of line angles.
    pub band: bool,
    /// The band's narrowest and widest, fractions of the image width (defaults 0.04
    /// and 0.6).
    pub band_min_width: f64,
    pub band_max_width: f64,
    /// Least difference between the band's inside and each side, grey levels
    /// (default 4).
    pub band_contrast: f64,
    /// Least length along which the band is verified, fraction of the image's
    /// shorter side (default 0.2).
    pub band_min_length: f64,
    /// Largest angle between the band's two edges, deg (default 30).
    pub band_max_angle_deg: f64,
    /// With no band, the widest band from one line to the image's border that
    /// counts as a pipe cut by the border (its line the centre line), fraction of
    /// the image width (default 0.25; 0: none).
    pub band_border_max_width: f64,
    /// Histogram bins over 180 deg (default 36, the paper's).
    pub histogram_bins: usize,
    /// Width of the modal window in bins, odd (default 7, 35 deg: keeps both edges of
    /// a close pipe converging in perspective; 1 is the paper's single bin).
    pub window_bins: usize,
}

impl Default for ExtractorParams {
    fn default() -> ExtractorParams {
        ExtractorParams {
            colour_edges: true,
            grey_weights: [0.0, 0.0, 1.0],
            blur_ksize: 5,
            blur_sigma: 0.0,
            canny_low: 8.0,
            canny_high: 24.0,
            l2_gradient: false,
            hough_rho_px: 1.0,
            hough_theta_deg: 1.0,
            hough_threshold_fraction: 0.3,
            max_lines: 40,
            band: true,
            band_min_width: 0.04,
            band_max_width: 0.6,
            band_contrast: 4.0,
            band_min_length: 0.2,
            band_max_angle_deg: 30.0,
            band_border_max_width: 0.25,
            histogram_bins: 36,
            window_bins: 7,
        }
    }
}

/// A parameter out of its range, named as in the parameter file.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("extractor.{name} = {value}: {expected}")]
pub struct ParamError {
    pub name: &'static str,
    pub value: String,
    pub expected: &'static str,
}

impl ExtractorParams {
    /// The paper's chain: the blue channel's grey frame, its edges and the histogram
    /// of line angles, with the thresholds measured best for it (Canny 15 and 45), and edges, lines and centre line exactly OpenCV's on the same grey
    /// frame.
    pub fn paper() -> ExtractorParams {
        ExtractorParams {
            colour_edges: false,
            canny_low: 15.0,
            canny_high: 45.0,
            band: false,
            ..ExtractorParams::default()
        }
    }

    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), ParamError> {
        let err = |name, value: &dyn std::fmt::Display, expected| {
            Err(ParamError {
                name,
                value: value.to_string(),
                expected,
            })
        };
        let finite_pos = |v: f64| v.is_finite() && v > 0.0;
        if GreyWeights::new(self.grey_weights).is_err() {
            return err(
                "grey_weights",
                &format!("{:?}", self.grey_weights),
                "three weights >= 0 summing to 1",
            );
        }
        if self.blur_ksize.is_multiple_of(2) || self.blur_ksize > 31 {
            return err("blur_ksize", &self.blur_ksize, "an odd size from 1 to 31");
        }
        if !(self.blur_sigma.is_finite() && self.blur_sigma >= 0.0) {
            return err("blur_sigma", &self.blur_sigma, "finite and >= 0");
        }
        if !(self.canny_low.is_finite() && self.canny_low >= 0.0) {
            return err("canny_low", &self.canny_low, "finite and >= 0");
        }
        if !(self.canny_high.is_finite() && self.canny_high >= 0.0) {
            return err("canny_high", &self.canny_high, "finite and >= 0");
        }
        if !finite_pos(self.hough_rho_px) || self.hough_rho_px > 100.0 {
            return err("hough_rho_px", &self.hough_rho_px, "in (0, 100] px");
        }
        if !finite_pos(self.hough_theta_deg) || self.hough_theta_deg > 90.0 {
            return err("hough_theta_deg", &self.hough_theta_deg, "in (0, 90] deg");
        }
        if !(0.0..=10.0).contains(&self.hough_threshold_fraction) {
            return err(
                "hough_threshold_fraction",
                &self.hough_threshold_fraction,
                "in [0, 10]",
            );
        }
        if self.max_lines == 0 {
            return err("max_lines", &self.max_lines, "at least 1");
        }
        let fraction = |v: f64| (0.0..=1.0).contains(&v);
        if !fraction(self.band_min_width) {
            return err("band_min_width", &self.band_min_width, "in [0, 1]");
        }
        if !fraction(self.band_max_width) || self.band_max_width < self.band_min_width {
            return err(
                "band_max_width",
                &self.band_max_width,
                "in [band_min_width, 1]",
            );
        }
        if !(self.band_contrast.is_finite() && self.band_contrast >= 0.0) {
            return err("band_contrast", &self.band_contrast, "finite and >= 0");
        }
        if !fraction(self.band_min_length) {
            return err("band_min_length", &self.band_min_length, "in [0, 1]");
        }
        if !(0.0..=90.0).contains(&self.band_max_angle_deg) {
            return err(
                "band_max_angle_deg",
                &self.band_max_angle_deg,
                "in [0, 90] deg",
            );
        }
        if !fraction(self.band_border_max_width) {
            return err(
                "band_border_max_width",
                &self.band_border_max_width,
                "in [0, 1]",
            );
        }
        if !(2..=360).contains(&self.histogram_bins) {
            return err("histogram_bins", &self.histogram_bins, "from 2 to 360");
        }
        if self.window_bins.is_multiple_of(2) || self.window_bins > self.histogram_bins {
            return err(
                "window_bins",
                &self.window_bins,
                "odd and at most histogram_bins",
            );
        }
        Ok(())
    }

    /// The Hough vote threshold for a `width` x `height` image.
    pub fn hough_threshold(&self, width: usize, height: usize) -> u32 {
        (self.hough_threshold_fraction * width.min(height) as f64).floor() as u32
    }

    fn band_params(&self) -> BandParams {
        BandParams {
            min_width: self.band_min_width,
            max_width: self.band_max_width,
            contrast: self.band_contrast,
            min_length: self.band_min_length,
            max_angle: self.band_max_angle_deg.to_radians(),
            border_max_width: self.band_border_max_width,
        }
    }

    fn hough(&self, width: usize, height: usize) -> HoughParams {
        HoughParams {
            rho_step: self.hough_rho_px,
            theta_step: self.hough_theta_deg.to_radians(),
            threshold: self.hough_threshold(width, height),
            max_lines: self.max_lines,
        }
    }
}

/// Time spent in each stage of the last frame.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    pub grey: Duration,
    pub blur: Duration,
    pub canny: Duration,
    pub hough: Duration,
    /// The band check or the histogram.
    pub centre_line: Duration,
}

impl StageTimes {
    pub fn total(&self) -> Duration {
        self.grey + self.blur + self.canny + self.hough + self.centre_line
    }
}

/// One frame's result: the centre line and what it was found from.
#[derive(Debug, Clone, Default)]
pub struct Extraction {
    pub centre: CentreLine,
    pub width: usize,
    pub height: usize,
    /// Hough lines, strongest first (pixel-index form).
    pub lines: Vec<Line>,
    pub edges: Edges,
    pub times: StageTimes,
}

/// The extraction for one image stream.
#[derive(Debug)]
pub struct Extractor {
    params: ExtractorParams,
    weights: GreyWeights,
    kernel: GaussianKernel,
    hough: Option<Hough>,
    /// The planes edges are found in (the first `planes_used`): the opponent
    /// planes of a colour frame, else the grey frame alone.
    planes: [Vec<u8>; 3],
    planes_used: usize,
    blurred: [Vec<u8>; 3],
    /// One plane's edges while the planes' edges are merged.
    plane_edges: Edges,
    /// Non-zero on the edge pixels of the frame.
    edge_map: Vec<u8>,
    blur_scratch: BlurScratch,
    canny_scratch: CannyScratch,
    band_scratch: BandScratch,
}

impl Extractor {
    /// Validates the parameters; tables for an image size are built on its first
    /// frame.
    pub fn new(params: ExtractorParams) -> Result<Extractor, ParamError> {
        params.validate()?;
        Ok(Extractor {
            weights: GreyWeights::new(params.grey_weights).expect("validated"),
            kernel: GaussianKernel::new(params.blur_ksize, params.blur_sigma),
            params,
            hough: None,
            planes: Default::default(),
            planes_used: 1,
            blurred: Default::default(),
            plane_edges: Edges::default(),
            edge_map: Vec::new(),
            blur_scratch: BlurScratch::default(),
            canny_scratch: CannyScratch::default(),
            band_scratch: BandScratch::default(),
        })
    }

    pub fn params(&self) -> &ExtractorParams {
        &self.params
    }

    /// The grey frame of the last extraction (row-major, width x height): with
    /// `colour_edges`, the brightness plane of a colour frame.
    pub fn grey(&self) -> &[u8] {
        &self.planes[self.planes_used - 1]
    }

    /// Extracts the centre line of a checked image into `out`.
    pub fn extract(&mut self, image: &ImageView, out: &mut Extraction) {
        let t0 = Instant::now();
        if self.params.colour_edges && image.encoding != Encoding::Mono8 {
            image.to_opponent(&mut self.planes);
            self.planes_used = 3;
        } else {
            image.to_grey(&self.weights, &mut self.planes[0]);
            self.planes_used = 1;
        }
        let t1 = Instant::now();
        self.extract_planes(image.width, image.height, out, t0, t1);
    }

    /// Extracts the centre line of a grey frame (row-major, `width` x `height`).
    pub fn extract_grey(&mut self, grey: &[u8], width: usize, height: usize, out: &mut Extraction) {
        assert_eq!(grey.len(), width * height, "grey frame size");
        let t0 = Instant::now();
        self.planes[0].clear();
        self.planes[0].extend_from_slice(grey);
        self.planes_used = 1;
        let t1 = Instant::now();
        self.extract_planes(width, height, out, t0, t1);
    }

    fn extract_planes(
        &mut self,
        width: usize,
        height: usize,
        out: &mut Extraction,
        t0: Instant,
        t1: Instant,
    ) {
        let p = &self.params;
        let used = self.planes_used;
        for (plane, blurred) in self.planes[..used].iter().zip(&mut self.blurred) {
            gaussian_blur(
                &self.kernel,
                plane,
                width,
                height,
                blurred,
                &mut self.blur_scratch,
            );
        }
        let t2 = Instant::now();
        let thresholds = CannyThresholds {
            low: p.canny_low,
            high: p.canny_high,
            l2_gradient: p.l2_gradient,
        };
        let want_map = p.band || used > 1;
        if want_map {
            self.edge_map.clear();
            self.edge_map.resize(width * height, 0);
        }
        for blurred in &self.blurred[..used] {
            let edges = if used == 1 {
                &mut out.edges
            } else {
                &mut self.plane_edges
            };
            canny(
                &thresholds,
                blurred,
                width,
                height,
                edges,
                &mut self.canny_scratch,
            );
            if want_map {
                for (&x, &y) in edges.xs.iter().zip(&edges.ys) {
                    self.edge_map[y as usize * width + x as usize] = 1;
                }
            }
        }
        if used > 1 {
            // The merged edges in row-major order, as one plane's would be.
            let edges = &mut out.edges;
            (edges.width, edges.height) = (width, height);
            edges.xs.clear();
            edges.ys.clear();
            for (i, _) in self.edge_map.iter().enumerate().filter(|(_, e)| **e != 0) {
                edges.xs.push((i % width) as i32);
                edges.ys.push((i / width) as i32);
            }
        }
        let t3 = Instant::now();
        if self
            .hough
            .as_ref()
            .is_none_or(|h| h.size() != (width, height))
        {
            self.hough = Some(Hough::new(p.hough(width, height), width, height));
        }
        let hough = self.hough.as_mut().expect("built above");
        hough.lines(&out.edges, &mut out.lines);
        let t4 = Instant::now();
        out.centre = if p.band {
            let [a, b, c] = &self.blurred;
            let planes: [&[u8]; 3] = [a, b, c];
            band_centre(
                &out.lines,
                &planes[..used],
                &self.edge_map,
                width,
                height,
                &p.band_params(),
                &mut self.band_scratch,
            )
        } else {
            let histogram = CentreLineParams {
                bins: p.histogram_bins,
                window_bins: p.window_bins,
            };
            centre_line(&out.lines, width, height, &histogram)
        };
        let t5 = Instant::now();
        out.width = width;
        out.height = height;
        out.times = StageTimes {
            grey: t1 - t0,
            blur: t2 - t1,
            canny: t3 - t2,
            hough: t4 - t3,
            centre_line: t5 - t4,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_are_named() {
        ExtractorParams::default().validate().expect("defaults");
        let bad = ExtractorParams {
            blur_ksize: 4,
            ..Default::default()
        };
        assert_eq!(
            bad.validate().unwrap_err().to_string(),
            "extractor.blur_ksize = 4: an odd size from 1 to 31"
        );
        let bad = ExtractorParams {
            canny_high: f64::NAN,
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("canny_high = NaN")
        );
        let bad = ExtractorParams {
            window_bins: 2,
            ..Default::default()
        };
        assert!(Extractor::new(bad).is_err());
    }

    #[test]
    fn a_synthetic_bright_bar_is_found() {
        // A bright vertical bar 20 px wide centred on x = 100 of a 240 x 160 frame.
        let (w, h) = (240, 160);
        let grey: Vec<u8> = (0..w * h)
            .map(|i| {
                if (90..110).contains(&(i % w)) {
                    180
                } else {
                    60
                }
            })
            .collect();
        let mut x = Extractor::new(ExtractorParams::default()).unwrap();
        let mut out = Extraction::default();
        x.extract_grey(&grey, w, h, &mut out);
        let c = out.centre;
        assert!(
            c.detected && c.heading.abs() < 1f64.to_radians(),
            "{c:?} {:?}",
            out.lines
        );
        // The bar spans pixel corners 90..110: centre at 100 (pixel-corner form).
        assert!((c.rho - 100.0).abs() <= 1.0, "{c:?}");
        assert!((c.distance_to_centre - 20.0).abs() <= 1.0, "{c:?}");
        assert!((c.spread - 20.0).abs() <= 2.0, "{c:?}");
        // A flat frame has no line.
        x.extract_grey(&vec![90; w * h], w, h, &mut out);
        assert!(!out.centre.detected && out.lines.is_empty());
    }
}
