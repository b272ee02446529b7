//! The vehicle-side safety layer between a decision and the thrusters, each rule off
//! unless its parameter sets it and each said in the log when it acts (the rules are
//! the safety table of docs/architecture.md). The envelope is a virtual cage: outside
//! it (deeper than the maximum depth, or nearer the seabed than the minimum altitude)
//! every decision is cut to zero thrust, so a positively buoyant vehicle rises back
//! into it, until the navigation says it is inside again. The slew-rate limit bounds
//! how fast each setpoint may change between decisions, by their stamps (so a replay
//! limits as the vehicle did); fail-safe zeros are never slowed, and after one that
//! answered no observation (the start) the first decision holds zero and the next ramp.
//! Navigation older than the input timeout already means zero thrust (the core's
//! watchdog). Disabled (the node's ~/disable_thrusters), every decision is cut to zero
//! until ~/enable_thrusters.

use auv_msgs::builtin_interfaces::Time;

/// The safety parameters (none set: the layer passes every decision through).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SafetySettings {
    /// Deepest the vehicle may be driven, m.
    pub max_depth_m: Option<f64>,
    /// Nearest the seabed it may be driven, m (applies while the altitude is known).
    pub min_altitude_m: Option<f64>,
    /// Fastest a setpoint may change, full-scale units per second (1: from zero to
    /// full thrust in a second).
    pub max_slew_per_s: Option<f64>,
}

impl SafetySettings {
    /// Whether a rule needs the depth and altitude, which only navigation with them
    /// (COLA2's NavSts) gives.
    pub fn needs_depth(&self) -> bool {
        self.max_depth_m.is_some() || self.min_altitude_m.is_some()
    }
}

/// What the layer did to a decision.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Passed as decided.
    Passed,
    /// Disabled or outside the envelope: zero thrust, and why.
    Cut(String),
    /// The slew-rate limit slowed at least one setpoint.
    Slowed,
}

/// The layer's state: the last depth and altitude, and the setpoints last sent.
#[derive(Debug, Clone, Default)]
pub struct Safety {
    settings: SafetySettings,
    /// Depth and altitude, m (a negative or non-finite altitude is unknown).
    navigation: Option<(f64, f64)>,
    /// What went out last, and the stamp it answered (none: a zero before any).
    last: Option<(Option<Time>, Vec<f64>)>,
    /// Disabled by ~/disable_thrusters, until ~/enable_thrusters.
    disabled: bool,
}

impl Safety {
    pub fn new(settings: SafetySettings) -> Safety {
        Safety {
            settings,
            ..Safety::default()
        }
    }

    pub fn settings(&self) -> &SafetySettings {
        &self.settings
    }

    /// The navigation's depth and altitude, m.
    pub fn on_navigation(&mut self, depth_m: f64, altitude_m: f64) {
        self.navigation = Some((depth_m, altitude_m));
    }

    /// ~/enable_thrusters (`enable`) or ~/disable_thrusters was called: the line
    /// that says what changed, for the log and the service's answer.
    pub fn set_enabled(&mut self, enable: bool) -> &'static str {
        let line = match (enable, self.disabled) {
            (true, true) => "thrusters enabled: the policy is in control from its next decision",
            (true, false) => "thrusters were already enabled",
            (false, false) => "thrusters disabled: zero thrust until ~/enable_thrusters",
            (false, true) => "thrusters were already disabled",
        };
        self.disabled = !enable;
        line
    }

    /// Why a decision is cut to zero thrust, if it is: disabled thrusters, or the
    /// vehicle outside its envelope (or its depth unknown while a rule needs it).
    fn cut(&self) -> Option<String> {
        if self.disabled {
            return Some(
                "thrusters disabled (~/disable_thrusters) until ~/enable_thrusters".to_owned(),
            );
        }
        if !self.settings.needs_depth() {
            return None;
        }
        let Some((depth, altitude)) = self.navigation else {
            return Some("no depth yet for the depth and altitude envelope".to_owned());
        };
        if let Some(max) = self.settings.max_depth_m
            && (depth.is_nan() || depth > max)
        {
            return Some(format!(
                "depth {depth:.2} m is beyond the envelope's {max:.2} m (max_depth_m)"
            ));
        }
        if let Some(min) = self.settings.min_altitude_m
            && altitude.is_finite()
            && altitude >= 0.0
            && altitude < min
        {
            return Some(format!(
                "altitude {altitude:.2} m is below the envelope's {min:.2} m (min_altitude_m)"
            ));
        }
        None
    }

    /// Checks the decision `setpoints` of the observation stamped `stamp` against
    /// the rules, changing them in place.
    pub fn check(&mut self, stamp: Time, setpoints: &mut [f64]) -> Verdict {
        if let Some(why) = self.cut() {
            setpoints.fill(0.0);
            self.sent(stamp, setpoints);
            return Verdict::Cut(why);
        }
        let mut slowed = false;
        if let (Some(rate), Some((t0, last))) = (self.settings.max_slew_per_s, &self.last) {
            // From a zero that answered no observation (the start) nothing says how
            // long ago it was: the decision holds it, and the next ones ramp.
            let dt = t0.map_or(0.0, |t0| {
                (stamp.to_nanos() - t0.to_nanos()).max(0) as f64 * 1e-9
            });
            let step = rate * dt;
            for (s, l) in setpoints.iter_mut().zip(last) {
                let limited = s.clamp(l - step, l + step);
                slowed |= limited != *s;
                *s = limited;
            }
        }
        self.sent(stamp, setpoints);
        match slowed {
            true => Verdict::Slowed,
            false => Verdict::Passed,
        }
    }

    /// Zero thrust went out, answering the observation stamped `stamp` if any (a
    /// watchdog's zero keeps the last stamp): the slew starts from zero.
    pub fn zeroed(&mut self, stamp: Option<Time>, thrusters: usize) {
        let at = stamp.or(self.last.as_ref().and_then(|(t, _)| *t));
        self.last = Some((at, vec![0.0; thrusters]));
    }

    fn sent(&mut self, stamp: Time, setpoints: &[f64]) {
        self.last = Some((Some(stamp), setpoints.to_vec()));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(ms: i64) -> Time {
        Time::from_nanos(ms * 1_000_000)
    }

    #[test]
    fn with_no_rule_set_every_decision_passes() {
        let mut s = Safety::new(SafetySettings::default());
        let mut sp = [1.0, -1.0, 0.0];
        assert_eq!(s.check(at(0), &mut sp), Verdict::Passed);
        assert_eq!(sp, [1.0, -1.0, 0.0]);
    }

    #[test]
    fn the_envelope_cuts_decisions_deeper_than_the_maximum_depth_until_back_inside() {
        let mut s = Safety::new(SafetySettings {
            max_depth_m: Some(10.0),
            ..Default::default()
        });
        let mut sp = [0.5, 0.5];
        assert_eq!(
            s.check(at(0), &mut sp),
            Verdict::Cut("no depth yet for the depth and altitude envelope".into())
        );
        s.on_navigation(9.9, -1.0);
        assert_eq!(s.check(at(100), &mut sp), Verdict::Passed);
        s.on_navigation(10.2, -1.0);
        let mut sp = [0.5, 0.5];
        assert_eq!(
            s.check(at(200), &mut sp),
            Verdict::Cut("depth 10.20 m is beyond the envelope's 10.00 m (max_depth_m)".into())
        );
        assert_eq!(sp, [0.0, 0.0]);
        s.on_navigation(f64::NAN, -1.0);
        assert!(
            matches!(s.check(at(300), &mut [0.5]), Verdict::Cut(_)),
            "NaN depth"
        );
        s.on_navigation(9.0, -1.0);
        let mut sp = [0.5, 0.5];
        assert_eq!(s.check(at(400), &mut sp), Verdict::Passed);
        assert_eq!(sp, [0.5, 0.5]);
    }

    #[test]
    fn the_envelope_keeps_the_vehicle_off_the_seabed_while_the_altitude_is_known() {
        let mut s = Safety::new(SafetySettings {
            min_altitude_m: Some(2.0),
            ..Default::default()
        });
        s.on_navigation(5.0, 1.5);
        let mut sp = [0.5];
        assert_eq!(
            s.check(at(0), &mut sp),
            Verdict::Cut("altitude 1.50 m is below the envelope's 2.00 m (min_altitude_m)".into())
        );
        s.on_navigation(5.0, -1.0);
        assert_eq!(
            s.check(at(100), &mut [0.5]),
            Verdict::Passed,
            "altitude unknown"
        );
        s.on_navigation(5.0, 2.5);
        assert_eq!(s.check(at(200), &mut [0.5]), Verdict::Passed);
    }

    #[test]
    fn the_slew_limit_bounds_each_setpoints_change_by_the_stamps_and_zeros_are_immediate() {
        let mut s = Safety::new(SafetySettings {
            max_slew_per_s: Some(2.0),
            ..Default::default()
        });
        // The start's zero answered no observation: the first decision holds it.
        s.zeroed(None, 2);
        let mut sp = [1.0, 0.0];
        assert_eq!(s.check(at(0), &mut sp), Verdict::Slowed);
        assert_eq!(sp, [0.0, 0.0]);
        // 0.1 s at 2 per second: at most 0.2 either way.
        let mut sp = [1.0, -0.1];
        assert_eq!(s.check(at(100), &mut sp), Verdict::Slowed);
        assert_eq!(sp, [0.2, -0.1]);
        let mut sp = [1.0, -0.1];
        s.check(at(200), &mut sp);
        assert!((sp[0] - 0.4).abs() < 1e-12, "{sp:?}");
        // A fail-safe zero is not slowed, and the next decision ramps up from it.
        s.zeroed(Some(at(300)), 2);
        let mut sp = [1.0, 1.0];
        s.check(at(400), &mut sp);
        assert!((sp[0] - 0.2).abs() < 1e-12, "{sp:?}");
    }
}
