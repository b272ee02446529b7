//! The pipe's centre line as inputs of a pipeline model, beside the frame: the same
//! extraction the reward runs (auv_reward's, with the parameters the model was
//! trained with), so the policy need not learn from 84x84 grey pixels what the
//! extraction already finds on pipes of every look (docs/training.md, "The centre
//! line as an input").
//!
//! Five values, each continuous as the line turns (a line's heading wraps at +-90 deg,
//! where its signed offset changes sign with the normal, so neither is given as
//! such): detected (1, or 0 with every other value 0); sin and cos of twice the
//! heading (a line's direction, the same for heading and heading + 180 deg); and the
//! point of the line nearest the image centre, x right and y down, in half image
//! diagonals.

use auv_msgs::image::ImageView;
use auv_reward::{CentreLine, Extraction, Extractor, ExtractorParams};

/// Motion elements the centre line adds.
pub const CENTRE_LINE_INPUTS: usize = 5;

/// Appends the inputs of `centre`, found in a `width` x `height` px frame.
pub fn encode(centre: &CentreLine, width: usize, height: usize, out: &mut Vec<f32>) {
    if !centre.detected {
        out.extend([0.0; CENTRE_LINE_INPUTS]);
        return;
    }
    let half_diagonal = (width as f64).hypot(height as f64) / 2.0;
    let (sin, cos) = centre.heading.sin_cos();
    let (sin2, cos2) = (2.0 * centre.heading).sin_cos();
    let along = centre.offset / half_diagonal;
    out.extend([
        1.0,
        sin2 as f32,
        cos2 as f32,
        (along * cos) as f32,
        (along * sin) as f32,
    ]);
}

/// The extraction a deployed model runs on each frame (the trainer hands the
/// encoder the reward's extraction of the same frame instead).
#[derive(Debug)]
pub struct CentreLineFinder {
    extractor: Extractor,
    extraction: Extraction,
}

impl CentreLineFinder {
    /// Panics on parameters the contract check has not validated.
    pub fn new(params: ExtractorParams) -> CentreLineFinder {
        CentreLineFinder {
            extractor: Extractor::new(params).expect("validated by the contract"),
            extraction: Extraction::default(),
        }
    }

    /// The centre line of `image`.
    pub fn find(&mut self, image: &ImageView) -> &CentreLine {
        self.extractor.extract(image, &mut self.extraction);
        &self.extraction.centre
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn line(heading: f64, offset: f64) -> CentreLine {
        CentreLine {
            detected: true,
            heading,
            offset,
            ..CentreLine::default()
        }
    }

    fn inputs(c: &CentreLine) -> Vec<f32> {
        let mut out = Vec::new();
        encode(c, 300, 400, &mut out);
        out
    }

    #[test]
    fn a_centred_pipe_ahead_and_none() {
        assert_eq!(inputs(&line(0.0, 0.0)), [1.0, 0.0, 1.0, 0.0, 0.0]);
        assert_eq!(inputs(&CentreLine::default()), [0.0; 5]);
    }

    #[test]
    fn an_offset_line_gives_its_nearest_point_in_half_diagonals() {
        // Vertical line 125 px right of the centre of a 300 x 400 frame (half
        // diagonal 250 px).
        let v = inputs(&line(0.0, 125.0));
        assert!((v[3] - 0.5).abs() < 1e-6 && v[4].abs() < 1e-6, "{v:?}");
    }

    #[test]
    fn the_inputs_are_continuous_where_the_heading_wraps() {
        // The same horizontal line 50 px below the centre, folded on either side
        // of the wrap: heading just under +90 deg with the normal down, or -90 deg
        // with the normal up and the offset negated.
        let below = inputs(&line(FRAC_PI_2 - 1e-9, 50.0));
        let wrapped = inputs(&line(-FRAC_PI_2, -50.0));
        for (a, b) in below.iter().zip(&wrapped) {
            assert!((a - b).abs() < 1e-6, "{below:?} vs {wrapped:?}");
        }
        assert!((below[4] - 0.2).abs() < 1e-6, "{below:?}");
    }
}
