//! The node: one decision per new primary observation (sonar scan or camera frame),
//! published on thrusters/setpoints with the observation's stamp and on policy/step
//! for recording. The watchdog runs at the control rate: while any input is older
//! than `input_timeout_s` (the primary one included: zero thrust is then repeated at
//! `rate_hz`) or a step fails, it commands zero thrust and says why, and says so
//! again when control resumes.

use crate::reload::Reloader;
use anyhow::{Context, Result, bail};
use auv_msgs::auv::{EpisodeEvent, PolicyStep};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{PointStamped, TwistStamped};
use auv_msgs::image::ImageView;
use auv_msgs::sensor_msgs::{Image, Imu, LaserScan};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_policy::contract::{EncoderMeta, ObstacleEncoderMeta};
use auv_policy::encoder::BeaconHold;
use auv_policy::{Mode, Model, Motion, Observation, Runner, Sampler, Task};
use auv_runtime::{
    Latest, NodeConfig, ParamSpec, Publisher, RosNode, Subscriber, Throttle, held_back, qos,
    supersedes,
};
use std::collections::VecDeque;
use std::path::PathBuf;
use std::time::Duration;

const WARN_PERIOD: Duration = Duration::from_secs(5);

fn params() -> Vec<ParamSpec> {
    vec![
        ParamSpec::string(
            "model",
            "",
            "ONNX model file (docs/policy_contract.md); reloaded when it changes",
        ),
        ParamSpec::string(
            "mode",
            "deterministic",
            "deterministic (mean action) or stochastic (seeded samples)",
        ),
        ParamSpec::integer("seed", 0, "seed of the stochastic mode's sampling").range(0.0, 9.0e15),
        ParamSpec::double(
            "input_timeout_s",
            0.5,
            "an input older than this (wall clock) means zero thrust, s",
        )
        .range(0.01, 3600.0),
        ParamSpec::double(
            "beacon_timeout_s",
            2.0,
            "beacon models: no fix on beacon/relative for this long (wall clock) means zero \
             thrust; single lost fixes are normal and only age the one in use, s",
        )
        .range(0.01, 3600.0),
        ParamSpec::double(
            "sync_wait_s",
            0.05,
            "how long a decision waits for the twist and IMU stamped like its observation \
             (and, for beacon models, for beacon/progress to reach that stamp) before using \
             older ones (wall clock); lockstep runs can wait as long as the simulator does \
             (its lockstep_timeout_s), so a late message never changes the run, s",
        )
        .range(0.0, 3600.0),
        ParamSpec::double(
            "rate_hz",
            10.0,
            "watchdog rate: zero thrust is repeated at it while inputs are stale, Hz",
        )
        .range(0.1, 1000.0),
        ParamSpec::double(
            "reload_check_s",
            1.0,
            "how often the model file is checked for changes, s",
        )
        .range(0.05, 3600.0),
        ParamSpec::string(
            "robot_name",
            "girona500",
            "frame prefix of published headers",
        ),
    ]
}

pub fn print_help() {
    println!(
        "policy_node: ONNX PPO policy for the Girona 500.\n\n\
         usage: policy_node --ros-args -p model:=FILE.onnx [-p name:=value ...]\n\n\
         topics (in the node namespace, default /girona500):\n\
         \x20 in:  dvl/twist, imu/data, episode/events, and sonar/scan (obstacle models)\n\
         \x20      or camera/image_raw (pipeline models); beacon/relative and\n\
         \x20      beacon/progress (beacon models)\n\
         \x20 out: thrusters/setpoints (stamped with the observation), policy/step\n\nparameters:"
    );
    print!("{}", auv_runtime::params::help_table(&params()));
}

/// The primary observation topic of a task.
enum Primary {
    Scan(Subscriber<LaserScan>),
    Image(Subscriber<Image>),
}

/// A received primary observation.
enum Received {
    Scan(LaserScan),
    Image(Image),
}

impl Received {
    fn stamp(&self) -> Time {
        match self {
            Received::Scan(s) => s.header.stamp,
            Received::Image(i) => i.header.stamp,
        }
    }
}

impl Primary {
    fn topic(&self) -> &str {
        match self {
            Primary::Scan(s) => s.topic(),
            Primary::Image(s) => s.topic(),
        }
    }

    async fn next(&self, timeout: Duration) -> Result<Option<Received>, auv_runtime::RuntimeError> {
        Ok(match self {
            Primary::Scan(s) => s.recv_timeout(timeout).await?.map(Received::Scan),
            Primary::Image(s) => s.recv_timeout(timeout).await?.map(Received::Image),
        })
    }
}

/// The beacon input of a beacon model: the fixes received, how far the receiver has
/// got, and since when the input has been silent: the last fix of this episode, or
/// the first decision of the episode that wanted one (an episode starts without a fix,
/// as in training).
struct BeaconInput {
    sub: Subscriber<PointStamped>,
    /// beacon/progress: the stamps of the poses the receiver has handled, fix or not.
    progress: Latest<Header>,
    hold: BeaconHold,
    silent_since: Option<std::time::Instant>,
    seen: bool,
    timeout: Duration,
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

    /// Waits up to `wait` until the receiver has handled the pose stamped `stamp`, so
    /// every fix stamped before it is in; a receiver that has not told its progress
    /// (one that publishes only fixes) is not waited for.
    async fn reach(&mut self, stamp: Time, wait: Duration) -> Vec<auv_runtime::RuntimeError> {
        self.progress.reach_if_heard(stamp, wait).await
    }

    /// Takes every waiting fix (what was wrong with unusable ones goes into `bad`);
    /// the fix the step stamped `stamp` uses, and why the input is unusable if it is
    /// (the planner still takes the step: the vehicle moves while it holds).
    fn fix_for(
        &mut self,
        stamp: Time,
        bad: &mut Vec<String>,
    ) -> (Option<[f64; 2]>, Option<String>) {
        loop {
            match self.sub.try_recv() {
                Ok(Some(p)) => {
                    let stamp = p.header.stamp.to_nanos().max(0) as u64;
                    if self.hold.push(stamp, [p.point.x, p.point.y]) {
                        self.silent_since = Some(std::time::Instant::now());
                        self.seen = true;
                    } else if !(p.point.x.is_finite() && p.point.y.is_finite()) {
                        bad.push(format!(
                            "{}: a fix with a non-finite point",
                            self.sub.topic()
                        ));
                    }
                }
                Ok(None) => break,
                Err(e) => bad.push(e.to_string()),
            }
        }
        let silent = self
            .silent_since
            .get_or_insert_with(std::time::Instant::now)
            .elapsed();
        let unusable = (silent > self.timeout).then(|| {
            format!(
                "{}: no fix {} {:.2} s",
                self.sub.topic(),
                if self.seen { "for" } else { "received in" },
                silent.as_secs_f64()
            )
        });
        (self.hold.at(stamp.to_nanos().max(0) as u64), unusable)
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

struct Control {
    runner: Runner,
    primary: Primary,
    twist: Latest<TwistStamped>,
    imu: Latest<Imu>,
    events: Subscriber<EpisodeEvent>,
    /// Events received but stamped after the observation decided on last: they are
    /// about a later state, so they wait for its observation.
    pending_events: VecDeque<EpisodeEvent>,
    beacon: Option<BeaconInput>,
    setpoints: Publisher<Float64MultiArray>,
    steps: Publisher<PolicyStep>,
    reloader: Reloader,
    timeout: Duration,
    sync_wait: Duration,
    period: Duration,
    frame: String,
    /// Rate limit of the fail-safe warning; active while thrust is held at zero.
    failsafe: Throttle,
    bad_message: Throttle,
    late: Throttle,
    overtaken: Throttle,
    /// When the last primary observation arrived (wall clock).
    last_primary: std::time::Instant,
    /// The stamp decided on last and when it arrived.
    last_decided: Option<(Time, std::time::Instant)>,
}

pub fn run() -> Result<()> {
    let mut node = RosNode::from_env(NodeConfig {
        name: "policy_node",
        namespace: "/girona500",
        params: params(),
    })?;
    if let Some(arg) = node.user_args().first() {
        bail!("unexpected argument {arg:?}: policy_node takes ROS parameters (-p name:=value)");
    }
    let path = PathBuf::from(node.param_string("model")?);
    if path.as_os_str().is_empty() {
        bail!("parameter `model` is required: -p model:=FILE.onnx (see docs/policy_contract.md)");
    }
    let mode = match node.param_string("mode")?.as_str() {
        "deterministic" => Mode::Deterministic,
        "stochastic" => Mode::Stochastic,
        other => bail!("parameter `mode` = {other:?}: expected deterministic or stochastic"),
    };
    let model = Model::load(&path).context("parameter `model`")?;
    let task = model.meta().task;
    log::info!(
        "model {} ({} task, actions {:?}), {:?} mode",
        model.id(),
        task.name(),
        model.meta().action.names,
        mode
    );
    let sampler = Sampler::new(mode, node.param_i64("seed")? as u64);
    let primary = match task {
        Task::Obstacle => Primary::Scan(node.subscriber("sonar/scan", qos::reliable(10))?),
        Task::Pipeline => Primary::Image(node.subscriber("camera/image_raw", qos::reliable(5))?),
    };
    let beacon = match &model.meta().encoder {
        EncoderMeta::Obstacle(ObstacleEncoderMeta {
            beacon: Some(meta), ..
        }) => Some(BeaconInput {
            sub: node.subscriber("beacon/relative", qos::reliable(10))?,
            progress: Latest::new(node.subscriber("beacon/progress", qos::reliable(10))?),
            hold: BeaconHold::new(meta),
            silent_since: None,
            seen: false,
            timeout: Duration::from_secs_f64(node.param_f64("beacon_timeout_s")?),
        }),
        _ => None,
    };
    let mut control = Control {
        beacon,
        runner: Runner::new(model, sampler),
        primary,
        twist: Latest::new(node.subscriber("dvl/twist", qos::reliable(10))?),
        imu: Latest::new(node.subscriber("imu/data", qos::reliable(10))?),
        events: node.subscriber("episode/events", qos::reliable(100))?,
        pending_events: VecDeque::new(),
        setpoints: node.publisher("thrusters/setpoints", qos::reliable(10))?,
        // Deeper than the control topics: only recorders read it, and a recorder
        // that stalls (a chunk written, a busy core) must not lose training data.
        steps: node.publisher("policy/step", qos::reliable(qos::RECORDED_DEPTH))?,
        reloader: Reloader::new(
            path,
            Duration::from_secs_f64(node.param_f64("reload_check_s")?),
        ),
        timeout: Duration::from_secs_f64(node.param_f64("input_timeout_s")?),
        sync_wait: Duration::from_secs_f64(node.param_f64("sync_wait_s")?),
        period: Duration::from_secs_f64(1.0 / node.param_f64("rate_hz")?),
        frame: format!("{}/base_link", node.param_string("robot_name")?),
        failsafe: Throttle::new(WARN_PERIOD),
        bad_message: Throttle::new(WARN_PERIOD),
        late: Throttle::new(WARN_PERIOD),
        overtaken: Throttle::new(WARN_PERIOD),
        last_primary: std::time::Instant::now(),
        last_decided: None,
    };
    log::info!(
        "{} + dvl/twist + imu/data -> {}, {}",
        control.primary.topic(),
        control.setpoints.topic(),
        control.steps.topic()
    );
    let result = node.run_until_stopped(control.run());
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}

impl Control {
    async fn run(&mut self) -> Result<()> {
        // Zero thrust until the first decision.
        self.hold("waiting for the first observation", None)?;
        loop {
            self.poll_reload();
            let received = match self.primary.next(self.period).await {
                Ok(r) => r,
                Err(e) => {
                    self.bad(&e);
                    continue;
                }
            };
            let Some(received) = received else {
                for e in self.twist.drain().into_iter().chain(self.imu.drain()) {
                    self.bad(&e);
                }
                self.receive_events();
                let silent = self.last_primary.elapsed();
                if silent > self.timeout {
                    let why = format!(
                        "{}: no observation for {:.2} s",
                        self.primary.topic(),
                        silent.as_secs_f64()
                    );
                    self.hold(&why, None)?;
                }
                continue;
            };
            self.last_primary = std::time::Instant::now();
            let stamp = received.stamp();
            if !supersedes(self.last_decided, stamp, self.last_primary) {
                if let (Some(n), Some((last, _))) = (self.overtaken.hit(), self.last_decided) {
                    log::warn!(
                        "{} stamped {:.3} s arrived after the one of {:.3} s: skipped, a newer \
                         observation was already decided on{}",
                        self.primary.topic(),
                        stamp.as_secs_f64(),
                        last.as_secs_f64(),
                        held_back(n)
                    );
                }
                continue;
            }
            self.last_decided = Some((stamp, self.last_primary));
            let mut errors = self.twist.reach(stamp, self.sync_wait).await;
            errors.extend(self.imu.reach(stamp, self.sync_wait).await);
            if let Some(b) = &mut self.beacon {
                errors.extend(b.reach(stamp, self.sync_wait).await);
            }
            for e in errors {
                self.bad(&e);
            }
            self.apply_events(stamp);
            let (Some(twist), Some(imu)) = (
                self.twist.fresh_for(stamp, self.timeout),
                self.imu.fresh_for(stamp, self.timeout),
            ) else {
                let why = if self.twist.fresh_for(stamp, self.timeout).is_none() {
                    self.twist.why_stale()
                } else {
                    self.imu.why_stale()
                };
                self.hold(&why, Some(stamp))?;
                continue;
            };
            let oldest = twist.header.stamp.min(imu.header.stamp);
            if oldest < stamp
                && let Some(n) = self.late.hit()
            {
                log::warn!(
                    "no twist and IMU stamped {:.3} s within {:.3} s: deciding with those of {:.3} s \
                     (raise sync_wait_s for lockstep runs){}",
                    stamp.as_secs_f64(),
                    self.sync_wait.as_secs_f64(),
                    oldest.as_secs_f64(),
                    held_back(n)
                );
            }
            let motion = Motion::from_messages(twist, imu);
            let mut bad = Vec::new();
            let (beacon, unusable) = match &mut self.beacon {
                Some(input) => input.fix_for(stamp, &mut bad),
                None => (None, None),
            };
            for e in bad {
                self.bad(&e);
            }
            if let Some(why) = unusable {
                if let Received::Scan(scan) = &received
                    && let Err(e) = self.runner.track(obstacle(stamp, scan, motion, beacon))
                {
                    self.bad(&e);
                }
                self.hold(&why, Some(stamp))?;
                continue;
            }
            let result = match &received {
                Received::Scan(scan) => self.runner.step(obstacle(stamp, scan, motion, beacon)),
                Received::Image(image) => match ImageView::of(image) {
                    Ok(view) => self.runner.step(Observation::Pipeline {
                        image: view,
                        motion,
                    }),
                    Err(e) => Err(auv_policy::StepError::Encode(e.into())),
                },
            };
            match result {
                Ok(step) => {
                    if self.failsafe.clear() {
                        log::info!(
                            "inputs usable again: policy {} in control",
                            self.runner.model().id()
                        );
                    }
                    let values = step.decision.setpoints.to_vec();
                    self.setpoints.publish(
                        Setpoints {
                            stamp: Some(stamp),
                            values,
                        }
                        .to_msg(),
                    )?;
                    self.steps.publish(PolicyStep {
                        header: Header::new(stamp, &self.frame),
                        observation: step.observation,
                        action: step.decision.action,
                        log_prob: step.decision.log_prob,
                        value: step.decision.value,
                        model_id: self.runner.model().id().to_owned(),
                    })?;
                }
                Err(e) => {
                    let why = format!("{}: {e}", self.primary.topic());
                    self.hold(&why, Some(stamp))?;
                }
            }
        }
    }

    fn bad(&mut self, error: &dyn std::fmt::Display) {
        if let Some(n) = self.bad_message.hit() {
            log::warn!("{error}; message skipped{}", held_back(n));
        }
    }

    /// Zero thrust, stamped with the observation it answers if any, with a
    /// rate-limited warning saying why.
    fn hold(&mut self, why: &str, stamp: Option<Time>) -> Result<()> {
        if let Some(n) = self.failsafe.hit() {
            log::warn!("zero thrust: {why}{}", held_back(n));
        }
        let values = vec![0.0; auv_policy::contract::THRUSTERS];
        self.setpoints
            .publish(Setpoints { stamp, values }.to_msg())?;
        Ok(())
    }

    /// Takes the episode events received so far into `pending_events`. A RESET makes
    /// the events before it moot (they were of an episode that is over, or of a
    /// simulator that restarted with earlier stamps).
    fn receive_events(&mut self) {
        loop {
            match self.events.try_recv() {
                Ok(Some(e)) => {
                    if e.kind == EpisodeEvent::RESET {
                        self.pending_events.clear();
                    }
                    self.pending_events.push_back(e);
                }
                Ok(None) => return,
                Err(e) => self.bad(&e),
            }
        }
    }

    /// Applies the events stamped at or before the observation stamped `stamp`, as
    /// the simulator's step does before its observation (a waypoint reached moves the
    /// target at once); later ones wait. Events are ordered by arrival, and one
    /// simulator stamps them in order.
    fn apply_events(&mut self, stamp: Time) {
        self.receive_events();
        let due = |e: &EpisodeEvent| e.header.stamp.to_nanos() <= stamp.to_nanos();
        while self.pending_events.front().is_some_and(due) {
            let Some(e) = self.pending_events.pop_front() else {
                break;
            };
            let reset = e.kind == EpisodeEvent::RESET;
            match e.kind {
                EpisodeEvent::RESET => self.runner.reset(e.waypoint_index as usize),
                EpisodeEvent::WAYPOINT_REACHED => {
                    self.runner.waypoint_reached(e.waypoint_index as usize)
                }
                _ => continue,
            }
            if let Some(b) = &mut self.beacon {
                b.retarget(e.header.stamp, reset);
            }
        }
    }

    fn poll_reload(&mut self) {
        match self.reloader.poll() {
            None => {}
            Some(Ok(model)) => {
                let id = model.id().to_owned();
                match self.runner.swap(model) {
                    Ok(old) => log::info!("model {id} now in control (was {})", old.id()),
                    Err(e) => log::error!("{e}; keeping the running model"),
                }
            }
            Some(Err(e)) => log::error!("{e}; keeping model {}", self.runner.model().id()),
        }
    }
}
