//! Pipeline-following reward (paper eq. 7): r = u cos(psi_c) - d_c / d_max, with u the
//! surge velocity (m/s), psi_c the centre line's angle from the image's forward
//! (vertical) axis folded into [-pi/2, pi/2), so the heading term is u exactly when
//! the pipe runs along the forward axis and 0 when it crosses the view, d_c the
//! distance from the image centre to the centre line and d_max half the image
//! diagonal (px). A frame without a pipe is worth -lost_penalty, and after
//! `lost_frames` of them in a row the pipeline counts as lost (one PIPELINE_LOST
//! event, re-armed by the next detection or an episode reset).

use super::{InputError, Term, Terms, WeightError, check_weights, finite};
use crate::centre_line::{CentreLine, half_diagonal};
use serde::{Deserialize, Serialize};

/// The YAML `pipeline:` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PipelineRewardParams {
    /// Reward of a frame without a pipe is -lost_penalty (default 1).
    pub lost_penalty: f64,
    /// Consecutive frames without a pipe before PIPELINE_LOST (default 10: one
    /// second at the camera's 10 Hz).
    pub lost_frames: u32,
}

impl Default for PipelineRewardParams {
    fn default() -> PipelineRewardParams {
        PipelineRewardParams {
            lost_penalty: 1.0,
            lost_frames: 10,
        }
    }
}

impl PipelineRewardParams {
    pub fn validate(&self) -> Result<(), WeightError> {
        check_weights(
            "pipeline",
            &[("lost_penalty", self.lost_penalty)],
            &["lost_penalty"],
        )?;
        if self.lost_frames == 0 {
            return Err(WeightError {
                section: "pipeline",
                name: "lost_frames",
                value: 0.0,
                extra: " and at least 1",
            });
        }
        Ok(())
    }
}

/// The reward of one frame and whether the pipeline was just declared lost.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineOutcome {
    pub terms: Terms,
    pub lost: bool,
}

/// Eq. 7 with the lost-pipeline bookkeeping of one episode.
#[derive(Debug, Clone)]
pub struct PipelineReward {
    params: PipelineRewardParams,
    missing: u32,
}

impl PipelineReward {
    pub fn new(params: PipelineRewardParams) -> Result<PipelineReward, WeightError> {
        params.validate()?;
        Ok(PipelineReward { params, missing: 0 })
    }

    /// Starts a new episode.
    pub fn reset(&mut self) {
        self.missing = 0;
    }

    /// Frames in a row without a pipe, up to the last one stepped.
    pub fn unseen_frames(&self) -> u32 {
        self.missing
    }

    /// The reward of a frame of `width` x `height` px whose centre line is `centre`,
    /// with surge velocity `surge_m_s`.
    pub fn step(
        &mut self,
        centre: &CentreLine,
        width: usize,
        height: usize,
        surge_m_s: f64,
    ) -> Result<PipelineOutcome, InputError> {
        let u = finite("surge velocity", surge_m_s)?;
        if !centre.detected {
            self.missing = self.missing.saturating_add(1);
            return Ok(PipelineOutcome {
                terms: Terms::of(vec![Term {
                    name: "pipeline_lost",
                    value: -self.params.lost_penalty,
                }]),
                lost: self.missing == self.params.lost_frames,
            });
        }
        self.missing = 0;
        Ok(PipelineOutcome {
            terms: Terms::of(vec![
                Term {
                    name: "heading",
                    value: u * centre.heading.cos(),
                },
                Term {
                    name: "centre_offset",
                    value: -centre.distance_to_centre / half_diagonal(width, height),
                },
            ]),
            lost: false,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seen(heading_deg: f64, distance: f64) -> CentreLine {
        CentreLine {
            detected: true,
            heading: heading_deg.to_radians(),
            distance_to_centre: distance,
            ..Default::default()
        }
    }

    #[test]
    fn hand_computed_eq_7() {
        let mut r = PipelineReward::new(Default::default()).unwrap();
        // 320 x 240: d_max = 200 px.
        let o = r.step(&seen(0.0, 0.0), 320, 240, 0.7).unwrap();
        assert_eq!((o.terms.total, o.lost), (0.7, false));
        let o = r.step(&seen(60.0, 50.0), 320, 240, 1.0).unwrap();
        assert!((o.terms.get("heading").unwrap() - 0.5).abs() < 1e-12);
        assert_eq!(o.terms.get("centre_offset"), Some(-0.25));
        assert!((o.terms.total - 0.25).abs() < 1e-12);
        // Leaning the other way is the same heading term.
        let o = r.step(&seen(-60.0, 50.0), 320, 240, 1.0).unwrap();
        assert!((o.terms.total - 0.25).abs() < 1e-12);
        // Across the view: only the offset counts.
        let o = r.step(&seen(-90.0, 0.0), 320, 240, 1.0).unwrap();
        assert!(o.terms.total.abs() < 1e-12);
    }

    #[test]
    fn lost_after_n_frames_once_and_rearmed() {
        let params = PipelineRewardParams {
            lost_penalty: 2.0,
            lost_frames: 3,
        };
        let mut r = PipelineReward::new(params).unwrap();
        let none = CentreLine::default();
        let lost: Vec<bool> = (0..5)
            .map(|_| r.step(&none, 64, 48, 1.0).unwrap().lost)
            .collect();
        assert_eq!(lost, [false, false, true, false, false]);
        assert_eq!(r.step(&none, 64, 48, 1.0).unwrap().terms.total, -2.0);
        r.step(&seen(0.0, 0.0), 64, 48, 1.0).unwrap();
        let lost: Vec<bool> = (0..3)
            .map(|_| r.step(&none, 64, 48, 1.0).unwrap().lost)
            .collect();
        assert_eq!(lost, [false, false, true]);
        r.reset();
        assert!(!r.step(&none, 64, 48, 1.0).unwrap().lost);
    }

    #[test]
    fn bad_input_and_params() {
        let mut r = PipelineReward::new(Default::default()).unwrap();
        assert!(r.step(&seen(0.0, 0.0), 64, 48, f64::NAN).is_err());
        let bad = PipelineRewardParams {
            lost_frames: 0,
            ..Default::default()
        };
        assert_eq!(
            PipelineReward::new(bad).unwrap_err().to_string(),
            "pipeline.lost_frames = 0: must be finite and at least 1"
        );
    }
}
