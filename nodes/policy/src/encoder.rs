//! Observation encoders (paper section IV.B-C), shared with the trainer: sonar ranges
//! and the one-hot waypoint code for obstacle avoidance, the camera frame resized to
//! the model's grey input for pipeline following, the motion vector for both, and the
//! running mean/std normalisation that travels with the model.

use crate::centre_input::{self, CentreLineFinder};
use crate::contract::{
    BeaconEncoderMeta, NormalizationMeta, ObstacleEncoderMeta, PipelineEncoderMeta, Stats,
};
use auv_msgs::image::{GreyWeights, ImageError, ImageView};
use auv_reward::CentreLine;
use std::collections::VecDeque;
use thiserror::Error;

/// An observation the model cannot be fed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EncodeError {
    #[error("{what} is {value} (must be finite)")]
    NotFinite { what: &'static str, value: f64 },
    #[error("sonar scan has {found} ranges, the model expects {expected} beams")]
    Beams { found: usize, expected: usize },
    #[error("waypoint index {index} is beyond the model's {count} waypoints")]
    Waypoint { index: usize, count: usize },
    #[error("camera frame: {0}")]
    Image(#[from] ImageError),
}

pub(crate) fn finite(what: &'static str, v: f64) -> Result<f64, EncodeError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(EncodeError::NotFinite { what, value: v })
    }
}

/// Body velocities and heading: surge and sway, m/s; yaw rate, rad/s; heading (yaw
/// from the IMU), rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    pub surge_m_s: f64,
    pub sway_m_s: f64,
    pub yaw_rate_rad_s: f64,
    pub heading_rad: f64,
}

impl Motion {
    /// [u, v, r, cos heading, sin heading] into `out`.
    fn encode(&self, out: &mut Vec<f32>) -> Result<(), EncodeError> {
        let h = finite("heading", self.heading_rad)?;
        out.extend([
            finite("surge velocity", self.surge_m_s)? as f32,
            finite("sway velocity", self.sway_m_s)? as f32,
            finite("yaw rate", self.yaw_rate_rad_s)? as f32,
            h.cos() as f32,
            h.sin() as f32,
        ]);
        Ok(())
    }
}

/// What an obstacle step steers for, besides what the sonar and the motion give.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Guidance {
    /// The waypoint tracked (its one-hot code).
    pub waypoint: usize,
    /// The beacon fix in use (body FLU x-y, m), for beacon models.
    pub beacon: Option<[f64; 2]>,
    /// The onboard planner's heading error (rad, to port positive), for models with
    /// the planner input.
    pub planner: Option<f64>,
}

/// The obstacle task's encoder: ranges / range_max in [0, 1] (+inf, no return, is 1;
/// -inf, too close to measure, is 0), and motion followed by the one-hot code of the
/// waypoint being tracked (none for a model of 0 waypoints: the paper's ablation
/// without the code), then for beacon models the fix: [range / range_max clipped to
/// 1, cos and sin of the bearing, 1], or [0, 0, 0, 0] when there is none.
#[derive(Debug, Clone)]
pub struct ObstacleEncoder {
    meta: ObstacleEncoderMeta,
}

impl ObstacleEncoder {
    pub fn new(meta: ObstacleEncoderMeta) -> ObstacleEncoder {
        ObstacleEncoder { meta }
    }

    pub fn waypoints(&self) -> usize {
        self.meta.waypoints
    }

    /// Encodes one step into `sensor` and `motion` (both cleared first).
    pub fn encode(
        &self,
        ranges: &[f32],
        motion: &Motion,
        guidance: Guidance,
        sensor: &mut Vec<f32>,
        motion_out: &mut Vec<f32>,
    ) -> Result<(), EncodeError> {
        let Guidance {
            waypoint,
            beacon,
            planner,
        } = guidance;
        sensor.clear();
        motion_out.clear();
        if ranges.len() != self.meta.beams {
            return Err(EncodeError::Beams {
                found: ranges.len(),
                expected: self.meta.beams,
            });
        }
        if self.meta.waypoints > 0 && waypoint >= self.meta.waypoints {
            return Err(EncodeError::Waypoint {
                index: waypoint,
                count: self.meta.waypoints,
            });
        }
        let max = self.meta.range_max_m as f32;
        for &d in ranges {
            let d = match d {
                f32::INFINITY => max,
                f32::NEG_INFINITY => 0.0,
                d => finite("sonar range", f64::from(d))? as f32,
            };
            sensor.push((d / max).clamp(0.0, 1.0));
        }
        motion.encode(motion_out)?;
        motion_out.extend((0..self.meta.waypoints).map(|i| f32::from(u8::from(i == waypoint))));
        if let Some(b) = &self.meta.beacon {
            match beacon {
                Some([x, y]) => {
                    let r = finite("beacon fix", x)?.hypot(finite("beacon fix", y)?);
                    let (c, s) = if r > 0.0 { (x / r, y / r) } else { (1.0, 0.0) };
                    motion_out.extend([
                        (r / b.range_max_m).min(1.0) as f32,
                        c as f32,
                        s as f32,
                        1.0,
                    ]);
                }
                None => motion_out.extend([0.0; 4]),
            }
        }
        if self.meta.planner.is_some() {
            match planner {
                Some(e) => {
                    let e = finite("planner heading error", e)?;
                    motion_out.extend([e.cos() as f32, e.sin() as f32, 1.0]);
                }
                None => motion_out.extend([0.0; 3]),
            }
        }
        Ok(())
    }
}

/// The beacon fixes a step may use, for the waypoint being tracked: the newest fix
/// stamped before the step (a fix reaches the vehicle after the pose it was measured
/// at, so a step never uses the fix of its own stamp, in the graph as in training),
/// taken since the target last changed and at most `max_age_s` old.
#[derive(Debug, Clone)]
pub struct BeaconHold {
    max_age_ns: u64,
    /// Stamp from which fixes are of the current target, ns.
    since_ns: u64,
    /// The latest fixes, oldest first: (stamp ns, body FLU x-y m).
    fixes: VecDeque<(u64, [f64; 2])>,
}

/// Fixes kept; a step only ever needs the newest before its stamp.
const HELD_FIXES: usize = 4;

impl BeaconHold {
    pub fn new(meta: &BeaconEncoderMeta) -> BeaconHold {
        BeaconHold {
            max_age_ns: (meta.max_age_s * 1e9) as u64,
            since_ns: 0,
            fixes: VecDeque::with_capacity(HELD_FIXES + 1),
        }
    }

    /// The target changed (RESET or WAYPOINT_REACHED stamped `stamp_ns`): older fixes
    /// were of the previous pinger. A stamp before the current one (a restarted
    /// simulator) drops every fix.
    pub fn retarget(&mut self, stamp_ns: u64) {
        if stamp_ns < self.since_ns {
            self.fixes.clear();
        }
        self.since_ns = stamp_ns;
        self.fixes.retain(|f| f.0 >= stamp_ns);
    }

    /// A fix arrived; one from before the current target, or not finite, is ignored
    /// (returns false).
    pub fn push(&mut self, stamp_ns: u64, fix: [f64; 2]) -> bool {
        if stamp_ns < self.since_ns || !fix.iter().all(|v| v.is_finite()) {
            return false;
        }
        let at = self.fixes.partition_point(|f| f.0 <= stamp_ns);
        self.fixes.insert(at, (stamp_ns, fix));
        if self.fixes.len() > HELD_FIXES {
            self.fixes.pop_front();
        }
        true
    }

    /// The fix a step stamped `stamp_ns` uses.
    pub fn at(&self, stamp_ns: u64) -> Option<[f64; 2]> {
        self.fixes
            .iter()
            .rev()
            .find(|f| f.0 < stamp_ns)
            .filter(|f| stamp_ns - f.0 <= self.max_age_ns)
            .map(|f| f.1)
    }
}

/// Per output pixel, the source pixels it averages and their weights.
type Taps = Vec<Vec<(usize, f32)>>;

/// Source pixels and weights of each output pixel of a 1-D area resize.
fn area_taps(src: usize, dst: usize) -> Taps {
    let scale = src as f64 / dst as f64;
    (0..dst)
        .map(|o| {
            let (lo, hi) = (o as f64 * scale, (o + 1) as f64 * scale);
            let mut taps = Vec::new();
            let mut i = lo.floor() as usize;
            while (i as f64) < hi && i < src {
                let cover = (hi.min(i as f64 + 1.0) - lo.max(i as f64)).max(0.0);
                if cover > 0.0 {
                    taps.push((i, (cover / scale) as f32));
                }
                i += 1;
            }
            taps
        })
        .collect()
}

/// The pipeline task's encoder: the frame in the model's grey weights, resized to the
/// model's input by area averaging (each output pixel the mean of the source area it
/// covers, as OpenCV's INTER_AREA), scaled to [0, 1]; and the motion vector.
/// Models with the centre-line input also get the pipe's centre line in the motion
/// vector ([`crate::centre_input`]).
#[derive(Debug)]
pub struct PipelineEncoder {
    meta: PipelineEncoderMeta,
    weights: GreyWeights,
    grey: Vec<u8>,
    rows: Vec<f32>,
    /// Taps for the last source size.
    taps: Option<((usize, usize), Taps, Taps)>,
    /// The extraction, for models with the centre-line input, and the centre line of
    /// the last frame encoded.
    finder: Option<CentreLineFinder>,
    centre: Option<CentreLine>,
}

impl PipelineEncoder {
    /// Panics on grey weights or extraction parameters the contract check has not
    /// validated.
    pub fn new(meta: PipelineEncoderMeta) -> PipelineEncoder {
        let weights = GreyWeights::new(meta.grey_weights).expect("validated by the contract");
        PipelineEncoder {
            finder: meta.centre_line.clone().map(CentreLineFinder::new),
            centre: None,
            meta,
            weights,
            grey: Vec::new(),
            rows: Vec::new(),
            taps: None,
        }
    }

    /// Encodes one frame and motion into `sensor` (height x width, row-major) and
    /// `motion` (both cleared first), finding the frame's centre line for models that
    /// take it.
    pub fn encode(
        &mut self,
        image: &ImageView,
        motion: &Motion,
        sensor: &mut Vec<f32>,
        motion_out: &mut Vec<f32>,
    ) -> Result<(), EncodeError> {
        self.encode_extracted(image, motion, None, sensor, motion_out)
    }

    /// The centre line of the last frame encoded, for models with the centre-line
    /// input.
    pub fn centre_line(&self) -> Option<&CentreLine> {
        self.centre.as_ref()
    }

    /// As [`PipelineEncoder::encode`], with the centre line already found in this
    /// frame by the model's own extraction parameters, if the caller has it (the
    /// trainer's reward extraction); ignored by a model without the centre-line
    /// input.
    pub fn encode_extracted(
        &mut self,
        image: &ImageView,
        motion: &Motion,
        centre: Option<&CentreLine>,
        sensor: &mut Vec<f32>,
        motion_out: &mut Vec<f32>,
    ) -> Result<(), EncodeError> {
        sensor.clear();
        motion_out.clear();
        motion.encode(motion_out)?;
        if let Some(finder) = &mut self.finder {
            let centre = centre.copied().unwrap_or_else(|| *finder.find(image));
            centre_input::encode(&centre, image.width, image.height, motion_out);
            self.centre = Some(centre);
        }
        image.to_grey(&self.weights, &mut self.grey);
        let (sw, sh) = (image.width, image.height);
        let (w, h) = (self.meta.width, self.meta.height);
        if self.taps.as_ref().is_none_or(|t| t.0 != (sw, sh)) {
            self.taps = Some(((sw, sh), area_taps(sw, w), area_taps(sh, h)));
        }
        let (_, tx, ty) = self.taps.as_ref().expect("built above");
        // Vertical pass first, over whole source rows (contiguous, so it vectorises),
        // then the horizontal pass over the few output rows.
        self.rows.resize(sw, 0.0);
        for taps in ty {
            self.rows.fill(0.0);
            for &(j, wt) in taps {
                let row = &self.grey[j * sw..(j + 1) * sw];
                for (acc, &g) in self.rows.iter_mut().zip(row) {
                    *acc += wt * f32::from(g);
                }
            }
            let rows = &self.rows;
            sensor.extend(
                tx.iter()
                    .map(|taps| taps.iter().map(|&(i, wt)| wt * rows[i]).sum::<f32>() / 255.0),
            );
        }
        Ok(())
    }
}

/// x' = clip((x - mean) / std, -clip, clip), in place; one-value stats apply to every
/// element.
pub fn normalize(x: &mut [f32], stats: &Stats, clip: f32) {
    let pick = |v: &[f32], i: usize| if v.len() == 1 { v[0] } else { v[i] };
    for (i, v) in x.iter_mut().enumerate() {
        *v = ((*v - pick(&stats.mean, i)) / pick(&stats.std, i)).clamp(-clip, clip);
    }
}

/// Normalises a sensor and a motion vector with a model's statistics.
pub fn normalize_observation(meta: &NormalizationMeta, sensor: &mut [f32], motion: &mut [f32]) {
    normalize(sensor, &meta.sensor, meta.clip);
    normalize(motion, &meta.motion, meta.clip);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion() -> Motion {
        Motion {
            surge_m_s: 0.5,
            sway_m_s: -0.1,
            yaw_rate_rad_s: 0.2,
            heading_rad: std::f64::consts::FRAC_PI_2,
        }
    }

    fn at(waypoint: usize, beacon: Option<[f64; 2]>) -> Guidance {
        Guidance {
            waypoint,
            beacon,
            planner: None,
        }
    }

    #[test]
    fn obstacle_vectors_by_hand() {
        let e = ObstacleEncoder::new(ObstacleEncoderMeta {
            beams: 5,
            range_max_m: 10.0,
            waypoints: 3,
            beacon: None,
            planner: None,
        });
        let (mut s, mut m) = (Vec::new(), Vec::new());
        e.encode(
            &[2.5, 10.0, f32::INFINITY, f32::NEG_INFINITY, 12.0],
            &motion(),
            at(1, None),
            &mut s,
            &mut m,
        )
        .unwrap();
        assert_eq!(s, [0.25, 1.0, 1.0, 0.0, 1.0]);
        let cos = std::f64::consts::FRAC_PI_2.cos() as f32;
        assert_eq!(m, [0.5, -0.1, 0.2, cos, 1.0, 0.0, 1.0, 0.0]);
        assert_eq!(
            e.encode(&[1.0; 4], &motion(), at(0, None), &mut s, &mut m),
            Err(EncodeError::Beams {
                found: 4,
                expected: 5
            })
        );
        assert_eq!(
            e.encode(&[1.0; 5], &motion(), at(3, None), &mut s, &mut m)
                .unwrap_err()
                .to_string(),
            "waypoint index 3 is beyond the model's 3 waypoints"
        );
        let err = e.encode(
            &[1.0, f32::NAN, 1.0, 1.0, 1.0],
            &motion(),
            at(0, None),
            &mut s,
            &mut m,
        );
        assert_eq!(
            err.unwrap_err().to_string(),
            "sonar range is NaN (must be finite)"
        );
        let bad = Motion {
            surge_m_s: f64::INFINITY,
            ..motion()
        };
        assert!(
            e.encode(&[1.0; 5], &bad, at(0, None), &mut s, &mut m)
                .is_err()
        );
        let no_code = ObstacleEncoder::new(ObstacleEncoderMeta {
            beams: 5,
            range_max_m: 10.0,
            waypoints: 0,
            beacon: None,
            planner: None,
        });
        no_code
            .encode(&[1.0; 5], &motion(), at(2, None), &mut s, &mut m)
            .unwrap();
        assert_eq!(m.len(), 5);
    }

    /// A one-beam beacon model's encoder, with this planner input.
    fn one_beam_beacon(planner: Option<crate::contract::PlannerMeta>) -> ObstacleEncoder {
        ObstacleEncoder::new(ObstacleEncoderMeta {
            beams: 1,
            range_max_m: 10.0,
            waypoints: 0,
            beacon: Some(BeaconEncoderMeta {
                range_max_m: 100.0,
                max_age_s: 0.5,
            }),
            planner,
        })
    }

    #[test]
    fn beacon_fixes_by_hand() {
        let e = one_beam_beacon(None);
        let (mut s, mut m) = (Vec::new(), Vec::new());
        e.encode(
            &[1.0],
            &motion(),
            at(0, Some([30.0, -40.0])),
            &mut s,
            &mut m,
        )
        .unwrap();
        assert_eq!(m[5..], [0.5, 0.6, -0.8, 1.0]);
        e.encode(&[1.0], &motion(), at(0, Some([300.0, 0.0])), &mut s, &mut m)
            .unwrap();
        assert_eq!(m[5..], [1.0, 1.0, 0.0, 1.0], "range clipped to 1");
        e.encode(&[1.0], &motion(), at(0, None), &mut s, &mut m)
            .unwrap();
        assert_eq!(m[5..], [0.0; 4]);
        assert!(
            e.encode(
                &[1.0],
                &motion(),
                at(0, Some([f64::NAN, 0.0])),
                &mut s,
                &mut m
            )
            .is_err()
        );
    }

    #[test]
    fn the_planner_heading_by_hand() {
        let e = one_beam_beacon(Some(crate::contract::PlannerMeta {
            sonar_mount_flu_m: [0.0; 2],
            beam_bearings_deg: vec![0.0],
            echo_max_m: 10.0,
            beacon_range_std_m: 0.0,
            beacon_bearing_std_deg: 0.0,
        }));
        let (mut s, mut m) = (Vec::new(), Vec::new());
        let with = |planner| Guidance {
            planner,
            ..at(0, None)
        };
        let half = std::f64::consts::FRAC_PI_2;
        e.encode(&[1.0], &motion(), with(Some(-half)), &mut s, &mut m)
            .unwrap();
        assert_eq!(m.len(), 12);
        assert_eq!(m[9..], [(-half).cos() as f32, -1.0, 1.0]);
        e.encode(&[1.0], &motion(), with(None), &mut s, &mut m)
            .unwrap();
        assert_eq!(m[9..], [0.0; 3]);
        let err = e.encode(&[1.0], &motion(), with(Some(f64::NAN)), &mut s, &mut m);
        assert_eq!(
            err.unwrap_err().to_string(),
            "planner heading error is NaN (must be finite)"
        );
    }

    #[test]
    fn a_step_uses_the_newest_earlier_fix_of_its_target() {
        let ms = 1_000_000u64;
        let mut h = BeaconHold::new(&BeaconEncoderMeta {
            range_max_m: 100.0,
            max_age_s: 0.25,
        });
        assert_eq!(h.at(100 * ms), None);
        assert!(h.push(100 * ms, [1.0, 0.0]));
        assert_eq!(h.at(100 * ms), None, "not the fix of its own stamp");
        assert_eq!(h.at(200 * ms), Some([1.0, 0.0]));
        assert!(h.push(300 * ms, [3.0, 0.0]));
        assert!(h.push(200 * ms, [2.0, 0.0]), "out of order is fine");
        assert_eq!(h.at(300 * ms), Some([2.0, 0.0]));
        assert_eq!(h.at(600 * ms), None, "older than max_age_s");
        h.retarget(300 * ms);
        assert_eq!(h.at(300 * ms), None, "fixes of the old target are gone");
        assert_eq!(
            h.at(350 * ms),
            Some([3.0, 0.0]),
            "one stamped at the change is of the new"
        );
        assert!(!h.push(250 * ms, [9.0, 0.0]));
        assert_eq!(h.at(400 * ms), Some([3.0, 0.0]));
        assert!(!h.push(500 * ms, [f64::INFINITY, 0.0]));
        h.retarget(0);
        assert_eq!(
            h.at(400 * ms),
            None,
            "a restarted simulator drops every fix"
        );
    }

    #[test]
    fn pipeline_frame_is_area_averaged_grey() {
        let mut e = PipelineEncoder::new(PipelineEncoderMeta {
            width: 2,
            height: 2,
            grey_weights: [0.0, 0.0, 1.0],
            centre_line: None,
        });
        // A 4x2 mono8 frame: each output pixel averages a 2x1 block.
        let data = [0u8, 255, 10, 20, 100, 100, 30, 50];
        let view = ImageView::new("mono8", 4, 2, 4, &data).unwrap();
        let (mut s, mut m) = (Vec::new(), Vec::new());
        e.encode(&view, &motion(), &mut s, &mut m).unwrap();
        let expect = [127.5, 15.0, 100.0, 40.0].map(|v: f32| v / 255.0);
        for (a, b) in s.iter().zip(expect) {
            assert!((a - b).abs() < 1e-6, "{s:?}");
        }
        assert_eq!(m.len(), 5);
        // 3 -> 2 columns: thirds split 1.5 source pixels per output.
        let taps = area_taps(3, 2);
        assert_eq!(taps[0], [(0, 2.0 / 3.0), (1, 1.0 / 3.0)]);
        assert_eq!(taps[1], [(1, 1.0 / 3.0), (2, 2.0 / 3.0)]);
    }

    #[test]
    fn normalisation_by_hand() {
        let stats = Stats {
            mean: vec![1.0, 2.0],
            std: vec![2.0, 0.5],
        };
        let mut x = [3.0, 2.0];
        normalize(&mut x, &stats, 5.0);
        assert_eq!(x, [1.0, 0.0]);
        let mut x = [100.0, -100.0];
        normalize(&mut x, &stats, 5.0);
        assert_eq!(x, [5.0, -5.0]);
        let one = Stats {
            mean: vec![0.5],
            std: vec![0.25],
        };
        let mut x = [0.0, 0.5, 1.0];
        normalize(&mut x, &one, 5.0);
        assert_eq!(x, [-2.0, 0.0, 2.0]);
    }
}
