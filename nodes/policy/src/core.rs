//! policy_node's behaviour without DDS: which observation is decided on, with which
//! twist, IMU, episode events and beacon fix, and when zero thrust is commanded
//! instead. Time is injected: every input is recorded with the instant it arrived
//! (`on_<input>`), and [`PolicyCore::poll`] makes the decisions due at an instant and
//! returns what to publish and log; [`PolicyCore::next_deadline`] says when to poll
//! again, [`PolicyCore::awaited`] which input a decision is waiting for. The node
//! binary only moves messages between DDS and this; a replay or a test feeds it
//! recorded messages and instants. The rules, one by one, are the policy table of
//! docs/architecture.md.

use crate::contract::{EncoderMeta, ObstacleEncoderMeta, THRUSTERS, Task};
use crate::encoder::BeaconHold;
use crate::navigation::motion_of_messages;
use crate::safety::{Safety, SafetySettings, Verdict};
use crate::{Model, Motion, Observation, Retarget, Runner, StepError};
use auv_msgs::Stamped;
use auv_msgs::auv::{EpisodeEvent, PolicyStep};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cola2_msgs::NavSts;
use auv_msgs::geometry_msgs::{PointStamped, TwistStamped};
use auv_msgs::image::ImageView;
use auv_msgs::sensor_frame::SensorFrame;
use auv_msgs::sensor_msgs::{Imu, LaserScan};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Header;
use auv_timing::dvl::DvlHold;
use auv_timing::{EventQueue, Recent, SYNC_HISTORY, Throttle, held_back, supersedes};
use std::time::{Duration, Instant};

/// How often a repeated warning is said again (with the count held back).
pub const WARN_PERIOD: Duration = Duration::from_secs(5);

/// The node's parameters that decide behaviour.
#[derive(Debug, Clone)]
pub struct Settings {
    /// An input that arrived longer ago than this (and is not of the step's stamp)
    /// means zero thrust.
    pub input_timeout: Duration,
    /// Beacon models: no accepted fix for this long means zero thrust.
    pub beacon_timeout: Duration,
    /// How long a decision waits for the twist, IMU (and beacon progress) of its
    /// observation's stamp before using older ones.
    pub sync_wait: Duration,
    /// Watchdog period: zero thrust is repeated at it while the observations stop.
    pub period: Duration,
    /// Frame id of policy/step headers.
    pub frame: String,
    /// The safety layer's rules (crate::safety).
    pub safety: SafetySettings,
}

/// policy_node's parameter defaults (its `--help` shows them).
impl Default for Settings {
    fn default() -> Settings {
        Settings {
            input_timeout: Duration::from_millis(500),
            beacon_timeout: Duration::from_secs(2),
            sync_wait: Duration::from_millis(50),
            period: Duration::from_millis(100),
            frame: "girona500/base_link".to_owned(),
            safety: SafetySettings::default(),
        }
    }
}

/// The names the inputs are reported by in warnings (the node's resolved topics).
#[derive(Debug, Clone)]
pub struct Topics {
    pub primary: String,
    pub twist: String,
    pub imu: String,
    pub beacon: String,
}

impl Topics {
    /// policy_node's topic names, relative to its namespace, for a model of `task`.
    pub fn relative(task: Task) -> Topics {
        Topics {
            primary: match task {
                Task::Obstacle => "sonar/scan",
                Task::Pipeline => "camera/image_raw",
            }
            .to_owned(),
            twist: "dvl/twist".to_owned(),
            imu: "imu/data".to_owned(),
            beacon: "beacon/relative".to_owned(),
        }
    }
}

/// A secondary input a decision can wait for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    Twist,
    Imu,
    BeaconProgress,
}

/// What the node does after a poll, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    /// On thrusters/setpoints: a decision, or zero thrust.
    Setpoints(Setpoints),
    /// On policy/step: the decision just published, for recording.
    Step(PolicyStep),
    /// A line for the log.
    Log(log::Level, String),
}

/// An observation taken, waiting for its other inputs.
struct Pending {
    observation: SensorFrame,
    stamp: Time,
    deadline: Instant,
}

/// The beacon input of a beacon model: fixes received since the last decision, how
/// far the receiver has got, and since when the input has been silent: the last
/// accepted fix of this episode, or the first decision of the episode that wanted one
/// (an episode starts without a fix, as in training).
struct BeaconInput {
    arrived: Vec<PointStamped>,
    /// beacon/progress: the stamps of the poses the receiver has handled, fix or not.
    progress: Recent<Header>,
    hold: BeaconHold,
    silent_since: Option<Instant>,
    seen: bool,
}

impl BeaconInput {
    /// The target changed at `stamp` (a RESET when `new_episode`, else a waypoint
    /// reached); a new episode starts without a fix and its silence counts afresh.
    fn retarget(&mut self, stamp: Time, new_episode: bool) {
        self.hold.retarget(stamp.to_nanos().max(0) as u64);
        if new_episode {
            self.silent_since = None;
            self.seen = false;
        }
    }

    /// Takes the fixes that arrived (what was wrong with unusable ones goes into
    /// `bad`); the fix the step stamped `stamp` uses, and why the input is unusable if
    /// it is (the planner still takes the step: the vehicle moves while it holds).
    /// Fixes are taken here, after the step's events, so a fix of a new episode
    /// counts for it.
    fn fix_for(
        &mut self,
        stamp: Time,
        now: Instant,
        timeout: Duration,
        topic: &str,
        bad: &mut Vec<String>,
    ) -> (Option<[f64; 2]>, Option<String>) {
        for p in self.arrived.drain(..) {
            let at = p.header.stamp.to_nanos().max(0) as u64;
            if self.hold.push(at, [p.point.x, p.point.y]) {
                self.silent_since = Some(now);
                self.seen = true;
            } else if !(p.point.x.is_finite() && p.point.y.is_finite()) {
                bad.push(format!("{topic}: a fix with a non-finite point"));
            }
        }
        let since = *self.silent_since.get_or_insert(now);
        let silent = now.saturating_duration_since(since);
        let unusable = (silent > timeout).then(|| {
            format!(
                "{topic}: no fix {} {:.2} s",
                if self.seen { "for" } else { "received in" },
                silent.as_secs_f64()
            )
        });
        (self.hold.at(stamp.to_nanos().max(0) as u64), unusable)
    }
}

/// policy_node as a state machine.
pub struct PolicyCore {
    runner: Runner,
    settings: Settings,
    topics: Topics,
    twist: Recent<TwistStamped>,
    imu: Recent<Imu>,
    /// The last DVL velocity with bottom lock, for pings without.
    dvl: DvlHold,
    /// Events received but stamped after the observation decided on last: they are
    /// about a later state, so they wait for its observation.
    events: EventQueue,
    beacon: Option<BeaconInput>,
    pending: Option<Pending>,
    /// When the last primary observation arrived.
    last_primary: Instant,
    /// When the watchdog looks next, while no observation comes.
    next_check: Instant,
    /// The stamp decided on last and when it arrived.
    last_decided: Option<(Time, Instant)>,
    /// Rate limit of the fail-safe warning; active while thrust is held at zero.
    failsafe: Throttle,
    safety: Safety,
    /// Rate limit of the slew-rate limit's note; active while it slows decisions.
    slewing: Throttle,
    bad_message: Throttle,
    late: Throttle,
    /// Rate limit of the warning that the twist and IMU held are all of later steps.
    ahead: Throttle,
    overtaken: Throttle,
    out: Vec<Output>,
}

impl PolicyCore {
    /// The node started at `now` with `runner`'s model: zero thrust until the first
    /// decision (the first poll returns it).
    pub fn new(runner: Runner, settings: Settings, topics: Topics, now: Instant) -> PolicyCore {
        let beacon = match &runner.model().meta().encoder {
            EncoderMeta::Obstacle(ObstacleEncoderMeta {
                beacon: Some(meta), ..
            }) => Some(BeaconInput {
                arrived: Vec::new(),
                progress: Recent::new(1),
                hold: BeaconHold::new(meta),
                silent_since: None,
                seen: false,
            }),
            _ => None,
        };
        let mut core = PolicyCore {
            runner,
            twist: Recent::new(SYNC_HISTORY),
            imu: Recent::new(SYNC_HISTORY),
            dvl: DvlHold::default(),
            events: EventQueue::new(),
            beacon,
            pending: None,
            last_primary: now,
            next_check: now + settings.period,
            last_decided: None,
            failsafe: Throttle::new(WARN_PERIOD),
            safety: Safety::new(settings.safety),
            slewing: Throttle::new(WARN_PERIOD),
            bad_message: Throttle::new(WARN_PERIOD),
            late: Throttle::new(WARN_PERIOD),
            ahead: Throttle::new(WARN_PERIOD),
            overtaken: Throttle::new(WARN_PERIOD),
            out: Vec::new(),
            settings,
            topics,
        };
        core.hold("waiting for the first observation", None, now);
        core
    }

    pub fn runner(&self) -> &Runner {
        &self.runner
    }

    /// Whether the model takes beacon fixes (beacon/relative and beacon/progress).
    pub fn wants_beacon(&self) -> bool {
        self.beacon.is_some()
    }

    pub fn on_twist(&mut self, m: TwistStamped, now: Instant) {
        self.twist.offer(m, now);
    }

    pub fn on_imu(&mut self, m: Imu, now: Instant) {
        self.imu.offer(m, now);
    }

    /// COLA2's navigator/navigation, in place of dvl/twist and imu/data: its body
    /// velocities and rates as the twist, its orientation as the IMU, one stamp.
    /// Its depth and altitude feed the safety layer's envelope.
    pub fn on_navigation(&mut self, m: &NavSts, now: Instant) {
        self.on_twist(m.twist_flu(), now);
        self.on_imu(m.imu_enu(), now);
        self.safety
            .on_navigation(m.position.depth, f64::from(m.altitude));
    }

    /// The node's ~/enable_thrusters (`enable`) or ~/disable_thrusters was called;
    /// returns the service's answer. Disabled, every decision from the next one
    /// is zero thrust (and no policy/step) until enabled again.
    pub fn on_thrusters_enabled(&mut self, enable: bool) -> String {
        let line = self.safety.set_enabled(enable).to_owned();
        self.log(log::Level::Info, line.clone());
        line
    }

    pub fn on_event(&mut self, e: EpisodeEvent) {
        self.events.push(e);
    }

    /// A beacon fix; taken by the next decision (ignored by models without a beacon).
    pub fn on_beacon_fix(&mut self, p: PointStamped) {
        if let Some(b) = &mut self.beacon {
            b.arrived.push(p);
        }
    }

    pub fn on_beacon_progress(&mut self, h: Header, now: Instant) {
        if let Some(b) = &mut self.beacon {
            b.progress.offer(h, now);
        }
    }

    /// A message that could not be used (undecodable): warned about, rate limited.
    pub fn on_bad_input(&mut self, error: &dyn std::fmt::Display, now: Instant) {
        if let Some(n) = self.bad_message.hit_at(now) {
            self.log(
                log::Level::Warn,
                format!("{error}; message skipped{}", held_back(n)),
            );
        }
    }

    /// A primary observation arrived at `now`. One stamped before the observation
    /// decided on last, arriving within a second of it, was overtaken in transit and
    /// is skipped; otherwise it waits for its other inputs (a decision still waiting
    /// is made first, with what it has).
    pub fn on_observation(&mut self, observation: SensorFrame, now: Instant) {
        if self.pending.is_some() {
            self.decide(now);
        }
        self.last_primary = now;
        self.next_check = now + self.settings.period;
        let stamp = observation.stamp();
        if !supersedes(self.last_decided, stamp, now) {
            if let (Some(n), Some((last, _))) = (self.overtaken.hit_at(now), self.last_decided) {
                self.log(
                    log::Level::Warn,
                    format!(
                        "{} stamped {:.3} s arrived after the one of {:.3} s: skipped, a newer \
                         observation was already decided on{}",
                        self.topics.primary,
                        stamp.as_secs_f64(),
                        last.as_secs_f64(),
                        held_back(n)
                    ),
                );
            }
            return;
        }
        self.last_decided = Some((stamp, now));
        self.pending = Some(Pending {
            observation,
            stamp,
            deadline: now + self.settings.sync_wait,
        });
    }

    /// The model file changed: the new model takes over if it is for the same task
    /// and encoding (the episode goes on), else the running one stays.
    pub fn swap_model(&mut self, model: Model) {
        let id = model.id().to_owned();
        let line = match self.runner.swap(model) {
            Ok(old) => (
                log::Level::Info,
                format!("model {id} now in control (was {})", old.id()),
            ),
            Err(e) => (log::Level::Error, format!("{e}; keeping the running model")),
        };
        self.log(line.0, line.1);
    }

    /// A model file that could not be loaded: the running one stays.
    pub fn reload_failed(&mut self, error: &dyn std::fmt::Display) {
        let line = format!("{error}; keeping model {}", self.runner.model().id());
        self.log(log::Level::Error, line);
    }

    /// The input the waiting decision needs next, if any: the twist and IMU of its
    /// stamp, and for beacon models the receiver's progress to it (once the receiver
    /// has been heard: one that only publishes fixes is not waited for).
    pub fn awaited(&self) -> Option<Input> {
        let p = self.pending.as_ref()?;
        if !self.twist.reached(p.stamp) {
            return Some(Input::Twist);
        }
        if !self.imu.reached(p.stamp) {
            return Some(Input::Imu);
        }
        self.beacon
            .as_ref()
            .filter(|b| b.progress.newest().is_some() && !b.progress.reached(p.stamp))
            .map(|_| Input::BeaconProgress)
    }

    /// When to poll next at the latest: the waiting decision's deadline, or the
    /// watchdog's next look.
    pub fn next_deadline(&self) -> Instant {
        self.pending
            .as_ref()
            .map_or(self.next_check, |p| p.deadline)
    }

    /// Makes what is due at `now`: the waiting decision once its inputs are in or its
    /// deadline has passed; the watchdog's zero thrust while the observations have
    /// stopped for longer than the input timeout. Returns what to publish and log.
    pub fn poll(&mut self, now: Instant) -> Vec<Output> {
        match &self.pending {
            Some(p) if self.awaited().is_none() || now >= p.deadline => self.decide(now),
            Some(_) => {}
            None if now >= self.next_check => {
                self.next_check = now + self.settings.period;
                let silent = now.saturating_duration_since(self.last_primary);
                if silent > self.settings.input_timeout {
                    let why = format!(
                        "{}: no observation for {:.2} s",
                        self.topics.primary,
                        silent.as_secs_f64()
                    );
                    self.hold(&why, None, now);
                }
            }
            None => {}
        }
        std::mem::take(&mut self.out)
    }

    /// Applies the events due at the observation stamped `stamp`: a RESET starts the
    /// episode's state afresh, a waypoint reached moves the target at once.
    fn apply_events(&mut self, stamp: Time) {
        for e in self.events.take_due(stamp) {
            let Some(change) = self.runner.on_event(e.kind, e.waypoint_index) else {
                continue;
            };
            if change == Retarget::NewEpisode {
                self.dvl.reset();
            }
            if let Some(b) = &mut self.beacon {
                b.retarget(e.header.stamp, change == Retarget::NewEpisode);
            }
        }
    }

    /// The waiting observation's decision, or zero thrust and why.
    fn decide(&mut self, now: Instant) {
        let Some(Pending {
            observation, stamp, ..
        }) = self.pending.take()
        else {
            return;
        };
        self.apply_events(stamp);
        let timeout = self.settings.input_timeout;
        let (twist, imu) = (
            self.twist.fresh_for(stamp, timeout, now),
            self.imu.fresh_for(stamp, timeout, now),
        );
        let (motion, oldest, newest) = match (twist, imu) {
            (Some(t), Some(i)) => match motion_of_messages(&mut self.dvl, t, i) {
                Ok(m) => {
                    let (a, b) = (t.header.stamp, i.header.stamp);
                    (m, a.min(b), a.max(b))
                }
                Err(lost) => {
                    let why = lost.describe(&self.topics.twist);
                    return self.hold(&why, Some(stamp), now);
                }
            },
            (None, _) => {
                let why = self.twist.why_stale(&self.topics.twist, now);
                return self.hold(&why, Some(stamp), now);
            }
            (_, None) => {
                let why = self.imu.why_stale(&self.topics.imu, now);
                return self.hold(&why, Some(stamp), now);
            }
        };
        if oldest < stamp
            && let Some(n) = self.late.hit_at(now)
        {
            let line = format!(
                "no twist and IMU stamped {:.3} s within {:.3} s: deciding with those of {:.3} s \
                 (raise sync_wait_s for lockstep runs){}",
                stamp.as_secs_f64(),
                self.settings.sync_wait.as_secs_f64(),
                oldest.as_secs_f64(),
                held_back(n)
            );
            self.log(log::Level::Warn, line);
        }
        if newest > stamp
            && let Some(n) = self.ahead.hit_at(now)
        {
            let line = format!(
                "{} and {} hold nothing stamped at or before {:.3} s (this node fell more than \
                 {SYNC_HISTORY} messages behind them, or joined after): deciding with those up \
                 to {:.3} s{}",
                self.topics.twist,
                self.topics.imu,
                stamp.as_secs_f64(),
                newest.as_secs_f64(),
                held_back(n)
            );
            self.log(log::Level::Warn, line);
        }
        let mut bad = Vec::new();
        let (beacon, unusable) = match &mut self.beacon {
            Some(input) => input.fix_for(
                stamp,
                now,
                self.settings.beacon_timeout,
                &self.topics.beacon,
                &mut bad,
            ),
            None => (None, None),
        };
        for e in bad {
            self.on_bad_input(&e, now);
        }
        if let Some(why) = unusable {
            if let SensorFrame::Scan(scan) = &observation
                && let Err(e) = self.runner.track(obstacle(stamp, scan, motion, beacon))
            {
                self.on_bad_input(&e, now);
            }
            return self.hold(&why, Some(stamp), now);
        }
        let result = match &observation {
            SensorFrame::Scan(scan) => self.runner.step(obstacle(stamp, scan, motion, beacon)),
            SensorFrame::Image(image) => match ImageView::of(image) {
                Ok(view) => self.runner.step(Observation::Pipeline {
                    image: view,
                    motion,
                }),
                Err(e) => Err(StepError::Encode(e.into())),
            },
        };
        match result {
            Ok(step) => {
                let mut setpoints = step.decision.setpoints.to_vec();
                match self.safety.check(stamp, &mut setpoints) {
                    Verdict::Cut(why) => return self.hold(&why, Some(stamp), now),
                    Verdict::Slowed => {
                        if let Some(n) = self.slewing.hit_at(now) {
                            let line = format!(
                                "slew limit: setpoints slowed to {} per s{}",
                                self.safety.settings().max_slew_per_s.unwrap_or_default(),
                                held_back(n)
                            );
                            self.log(log::Level::Info, line);
                        }
                    }
                    Verdict::Passed => {
                        self.slewing.clear();
                    }
                }
                if self.failsafe.clear() {
                    let line = format!(
                        "inputs usable again: policy {} in control",
                        self.runner.model().id()
                    );
                    self.log(log::Level::Info, line);
                }
                self.out.push(Output::Setpoints(Setpoints {
                    stamp: Some(stamp),
                    values: setpoints,
                }));
                self.out.push(Output::Step(PolicyStep {
                    header: Header::new(stamp, &self.settings.frame),
                    observation: step.observation,
                    action: step.decision.action,
                    log_prob: step.decision.log_prob,
                    value: step.decision.value,
                    model_id: self.runner.model().id().to_owned(),
                }));
            }
            Err(e) => {
                let why = format!("{}: {e}", self.topics.primary);
                self.hold(&why, Some(stamp), now);
            }
        }
    }

    /// Zero thrust, stamped with the observation it answers if any, with a
    /// rate-limited warning saying why.
    fn hold(&mut self, why: &str, stamp: Option<Time>, now: Instant) {
        if let Some(n) = self.failsafe.hit_at(now) {
            self.log(
                log::Level::Warn,
                format!("zero thrust: {why}{}", held_back(n)),
            );
        }
        self.safety.zeroed(stamp, THRUSTERS);
        self.out.push(Output::Setpoints(Setpoints {
            stamp,
            values: vec![0.0; THRUSTERS],
        }));
    }

    fn log(&mut self, level: log::Level, line: String) {
        self.out.push(Output::Log(level, line));
    }
}

/// The obstacle observation of a scan, with the twist and heading and the fix in use.
fn obstacle(
    stamp: Time,
    scan: &LaserScan,
    motion: Motion,
    beacon: Option<[f64; 2]>,
) -> Observation<'_> {
    Observation::Obstacle {
        stamp_ns: stamp.to_nanos().max(0) as u64,
        ranges: &scan.ranges,
        motion,
        beacon,
    }
}
