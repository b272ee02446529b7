//! The node: one reward per sensor message of its mode, stamped with that message's
//! stamp, computed from the surge/sway/yaw rate of dvl/twist at (or just before) the
//! same stamp. Inputs that cannot be used (a bad image, no fresh twist) are warned
//! about, rate limited per topic, and give no reward rather than a wrong one.

use super::progress::Progress;
use super::settings;
use anyhow::{Result, bail};
use auv_msgs::auv::{CenterLine, EpisodeEvent, Reward};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::geometry_msgs::{PointStamped, TwistStamped};
use auv_msgs::image::ImageView;
use auv_msgs::sensor_msgs::{Image, LaserScan};
use auv_msgs::std_msgs::Header;
use auv_reward::reward::approach::Approach;
use auv_reward::reward::obstacle::{ObstacleStep, obstacle_reward};
use auv_reward::reward::pipeline::PipelineReward;
use auv_reward::{Extraction, Extractor, RewardConfig, overlay};
use auv_runtime::{
    Latest, NodeConfig, ParamSpec, Publisher, RosNode, Subscriber, Throttle, held_back, qos,
};
use std::time::{Duration, Instant};

/// How often a repeating warning is repeated.
const WARN_PERIOD: Duration = Duration::from_secs(5);
/// Twists held for sensor messages that arrive behind the state (the simulator does
/// not wait for this node, so its queue can lag): 10 s at the 10 Hz control rate.
const TWIST_HISTORY: usize = 100;

fn params() -> Vec<ParamSpec> {
    let mut p = vec![
        ParamSpec::string(
            "mode",
            "pipeline",
            "pipeline (camera, eq. 7) or obstacle (sonar, eq. 5-6)",
        ),
        ParamSpec::bool(
            "debug_image",
            false,
            "publish hough/debug_image (pipeline mode)",
        ),
        ParamSpec::double(
            "twist_timeout_s",
            0.5,
            "a twist further than this from a sensor stamp is stale: no reward, s",
        )
        .range(0.0, 3600.0),
        ParamSpec::double(
            "sync_wait_s",
            0.05,
            "how long a reward waits for the twist stamped like its sensor message (and, with \
             the approach term, for beacon/progress to reach that stamp, or without it for \
             that stamp's fix) before using what it has (wall clock); lockstep runs can wait \
             as long as the simulator does, so a late message never moves a term to another \
             step, s",
        )
        .range(0.0, 3600.0),
        ParamSpec::double(
            "progress_period_s",
            0.0,
            "log a progress line (sim time, return, waypoints, collisions, heading error) this often; 0: never, wall s",
        )
        .range(0.0, 3600.0),
    ];
    p.extend(settings::params());
    p
}

pub fn print_help() {
    println!(
        "reward_node: rewards of the pipeline-following and obstacle-avoidance tasks.\n\n\
         usage: reward_node [--ros-args -p name:=value ...]\n\
         \x20      reward_node extract IMAGE.png... [--json] [--debug-out DIR] [--set KEY=VALUE]...\n\n\
         topics (in the node namespace, default /girona500):\n\
         \x20 in:  dvl/twist, episode/events, and camera/image_raw (pipeline) or sonar/scan (obstacle),\n\
         \x20      and beacon/relative (obstacle, when obstacle.approach_per_m > 0)\n\
         \x20 out: reward (auv_msgs/Reward), hough/center_line (auv_msgs/CenterLine),\n\
         \x20      hough/debug_image (with debug_image:=true), episode/events (PIPELINE_LOST)\n\nparameters:"
    );
    print!("{}", auv_runtime::params::help_table(&params()));
}

pub fn run() -> Result<()> {
    let mut node = RosNode::from_env(NodeConfig {
        name: "reward_node",
        namespace: "/girona500",
        params: params(),
    })?;
    if let Some(arg) = node.user_args().first() {
        bail!(
            "unexpected argument {arg:?}: reward_node takes ROS parameters (-p name:=value), or `extract IMAGE...`"
        );
    }
    let config = settings::from_node(&node)?;
    let mode = node.param_string("mode")?;
    if !matches!(mode.as_str(), "pipeline" | "obstacle") {
        bail!("parameter `mode` = {mode:?}: expected pipeline or obstacle");
    }
    let common = Common {
        twist: TwistSource {
            latest: Latest::with_history(
                node.subscriber("dvl/twist", qos::reliable(10))?,
                TWIST_HISTORY,
            ),
            timeout: Duration::from_secs_f64(node.param_f64("twist_timeout_s")?),
            wait: Duration::from_secs_f64(node.param_f64("sync_wait_s")?),
            stale: Throttle::new(WARN_PERIOD),
            bad: Throttle::new(WARN_PERIOD),
        },
        events: node.subscriber("episode/events", qos::reliable(100))?,
        // Deeper than the control topics: recorders and trainers read it, and one
        // that stalls must not lose rewards.
        rewards: node.publisher("reward", qos::reliable(qos::RECORDED_DEPTH))?,
        bad_input: Throttle::new(WARN_PERIOD),
        progress: Progress::new(node.param_f64("progress_period_s")?),
    };
    let result = match mode.as_str() {
        "pipeline" => {
            let task = Pipeline::new(&mut node, &config, common)?;
            node.run_until_stopped(task.run())
        }
        "obstacle" => {
            let task = Obstacle::new(&mut node, &config, common)?;
            node.run_until_stopped(task.run())
        }
        _ => unreachable!("mode checked above"),
    };
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}

/// What both modes share: the twist, the events, the reward output.
struct Common {
    twist: TwistSource,
    events: Subscriber<EpisodeEvent>,
    rewards: Publisher<Reward>,
    bad_input: Throttle,
    progress: Progress,
}

impl Common {
    /// The next message of `sub`; an undecodable one is warned about and skipped.
    async fn next<M: auv_msgs::RosMessage>(&mut self, sub: &Subscriber<M>) -> Result<M> {
        loop {
            match sub.recv().await {
                Ok(m) => return Ok(m),
                Err(e) => self.skip(&e),
            }
        }
    }

    /// A message that cannot be used: warned about (rate limited) and skipped.
    fn skip(&mut self, why: &dyn std::fmt::Display) {
        if let Some(n) = self.bad_input.hit() {
            log::warn!("{why}; message skipped{}", held_back(n));
        }
    }

    /// A bad input of a topic: warned about (rate limited), no reward.
    fn reject(&mut self, topic: &str, why: &dyn std::fmt::Display) {
        if let Some(n) = self.bad_input.hit() {
            log::warn!("{topic}: {why}; no reward for it{}", held_back(n));
        }
    }

    /// Publishes a reward and counts it in the progress line.
    fn publish(&mut self, reward: Reward) -> Result<()> {
        self.progress.reward(reward.header.stamp, reward.total);
        self.rewards.publish(reward)?;
        Ok(())
    }

    fn accept(&mut self, topic: &str) {
        if self.bad_input.clear() {
            log::info!("{topic}: usable input again");
        }
    }
}

/// The body velocities of dvl/twist, matched to sensor stamps.
struct TwistSource {
    latest: Latest<TwistStamped>,
    /// How far a twist's stamp may be from the sensor stamp it is used for.
    timeout: Duration,
    /// How long to wait for the twist of a sensor message's stamp (and the beacon's
    /// fixes) before using what is held (wall time).
    wait: Duration,
    stale: Throttle,
    bad: Throttle,
}

/// Surge and sway, m/s; yaw rate, rad/s.
type Velocities = (f64, f64, f64);

impl TwistSource {
    /// The velocities at `stamp`: waits briefly for a twist at least that recent,
    /// then takes the held twist stamped closest to it, if within the timeout.
    async fn at(&mut self, stamp: Time) -> Option<Velocities> {
        for e in self.latest.reach(stamp, self.wait).await {
            if let Some(n) = self.bad.hit() {
                log::warn!("{e}; message skipped{}", held_back(n));
            }
        }
        let fresh = self.latest.closest(stamp, self.timeout);
        match fresh {
            Some(t) => {
                if self.stale.clear() {
                    log::info!("{}: fresh again", self.latest.topic());
                }
                let (lin, ang) = (&t.twist.linear, &t.twist.angular);
                Some((lin.x, lin.y, ang.z))
            }
            None => {
                if let Some(n) = self.stale.hit() {
                    let last = self.latest.newest().map_or("none yet".to_owned(), |t| {
                        format!("last at {:?}", t.header.stamp)
                    });
                    log::warn!(
                        "{}: no twist within {} ms of stamp {stamp:?} ({last}); no reward{}",
                        self.latest.topic(),
                        self.timeout.as_millis(),
                        held_back(n)
                    );
                }
                None
            }
        }
    }
}

/// Pipeline following: a reward and a centre line per camera frame.
struct Pipeline {
    common: Common,
    images: Subscriber<Image>,
    lines: Publisher<CenterLine>,
    debug: Option<Publisher<Image>>,
    events_out: Publisher<EpisodeEvent>,
    extractor: Extractor,
    reward: PipelineReward,
    episode_id: u32,
}

impl Pipeline {
    fn new(node: &mut RosNode, config: &RewardConfig, common: Common) -> Result<Pipeline> {
        let debug = node.param_bool("debug_image")?;
        let task = Pipeline {
            images: node.subscriber("camera/image_raw", qos::reliable(5))?,
            lines: node.publisher("hough/center_line", qos::reliable(10))?,
            debug: if debug {
                Some(node.publisher("hough/debug_image", qos::reliable(5))?)
            } else {
                None
            },
            events_out: node.publisher("episode/events", qos::reliable(100))?,
            extractor: Extractor::new(config.extractor.clone())?,
            reward: PipelineReward::new(config.pipeline.clone())?,
            episode_id: 0,
            common,
        };
        log::info!(
            "pipeline mode: {} -> {}, {}{}",
            task.images.topic(),
            task.common.rewards.topic(),
            task.lines.topic(),
            if debug { ", hough/debug_image" } else { "" }
        );
        Ok(task)
    }

    async fn run(mut self) -> Result<()> {
        let mut out = Extraction::default();
        let mut overlay_rgb = Vec::new();
        loop {
            let image = self.common.next(&self.images).await?;
            while let Ok(Some(e)) = self.common.events.try_recv() {
                self.common.progress.event(&e);
                if e.kind == EpisodeEvent::RESET {
                    self.reward.reset();
                    self.episode_id = e.episode_id;
                }
            }
            let view = match ImageView::of(&image) {
                Ok(v) => v,
                Err(e) => {
                    self.common.reject(self.images.topic(), &e);
                    continue;
                }
            };
            self.common.accept(self.images.topic());
            self.extractor.extract(&view, &mut out);
            let c = &out.centre;
            self.lines.publish(CenterLine {
                header: image.header.clone(),
                detected: c.detected,
                rho: c.rho,
                theta: c.theta,
                distance_to_center: c.distance_to_centre,
                num_lines: c.num_lines as u32,
            })?;
            if let Some(debug) = &self.debug {
                overlay::draw(self.extractor.grey(), &out, &mut overlay_rgb);
                debug.publish(Image {
                    header: image.header.clone(),
                    height: out.height as u32,
                    width: out.width as u32,
                    encoding: "rgb8".to_owned(),
                    is_bigendian: 0,
                    step: 3 * out.width as u32,
                    data: overlay_rgb.clone(),
                })?;
            }
            let stamp = image.header.stamp;
            let Some((surge, _, _)) = self.common.twist.at(stamp).await else {
                continue;
            };
            let outcome = match self.reward.step(&out.centre, out.width, out.height, surge) {
                Ok(o) => o,
                Err(e) => {
                    self.common.reject("dvl/twist", &e);
                    continue;
                }
            };
            self.common
                .progress
                .frame(out.centre.detected.then_some(out.centre.heading));
            self.common
                .publish(outcome.terms.to_msg(image.header.clone()))?;
            if outcome.lost {
                log::warn!("pipeline lost at {stamp:?} (episode {})", self.episode_id);
                self.events_out.publish(EpisodeEvent {
                    header: Header {
                        stamp,
                        frame_id: image.header.frame_id.clone(),
                    },
                    kind: EpisodeEvent::PIPELINE_LOST,
                    waypoint_index: 0,
                    episode_id: self.episode_id,
                })?;
            }
        }
    }
}

/// Obstacle avoidance: a reward per sonar scan.
struct Obstacle {
    common: Common,
    scans: Subscriber<LaserScan>,
    params: auv_reward::reward::obstacle::ObstacleRewardParams,
    /// Events not yet attributed to a scan.
    pending: Vec<EpisodeEvent>,
    /// The beacon fixes, when the approach term is on.
    beacon: Option<BeaconFixes>,
}

impl Obstacle {
    fn new(node: &mut RosNode, config: &RewardConfig, common: Common) -> Result<Obstacle> {
        let beacon = if config.obstacle.approach_per_m > 0.0 {
            Some(BeaconFixes {
                sub: node.subscriber("beacon/relative", qos::reliable(10))?,
                progress: Latest::new(node.subscriber("beacon/progress", qos::reliable(10))?),
                pending: Vec::new(),
                newest_ns: None,
                approach: Approach::new(),
                missing: Throttle::new(WARN_PERIOD),
            })
        } else {
            None
        };
        let task = Obstacle {
            scans: node.subscriber("sonar/scan", qos::reliable(10))?,
            params: config.obstacle.clone(),
            pending: Vec::new(),
            beacon,
            common,
        };
        log::info!(
            "obstacle mode: {}{} -> {}",
            task.scans.topic(),
            task.beacon.as_ref().map_or(String::new(), |b| format!(
                ", {} (approach term)",
                b.sub.topic()
            )),
            task.common.rewards.topic()
        );
        Ok(task)
    }

    /// The events stamped at or before `stamp`, consumed: the last episode's come
    /// after its RESET, which is returned too, since those before it belonged to an
    /// episode whose scans are gone.
    fn events_until(&mut self, stamp: Time) -> Vec<EpisodeEvent> {
        while let Ok(Some(e)) = self.common.events.try_recv() {
            self.common.progress.event(&e);
            self.pending.push(e);
        }
        let t = stamp.to_nanos();
        let (mut due, later): (Vec<_>, Vec<_>) = self
            .pending
            .drain(..)
            .partition(|e| e.header.stamp.to_nanos() <= t);
        self.pending = later;
        let start = due
            .iter()
            .rposition(|e| e.kind == EpisodeEvent::RESET)
            .unwrap_or(0);
        due.drain(..start);
        due
    }

    async fn run(mut self) -> Result<()> {
        let mut ranges = Vec::new();
        loop {
            let scan = self.common.next(&self.scans).await?;
            let stamp = scan.header.stamp;
            let Some((surge, sway, yaw_rate)) = self.common.twist.at(stamp).await else {
                continue;
            };
            let events = self.events_until(stamp);
            let has = |kind: u8| events.iter().any(|e| e.kind == kind);
            let (waypoint_reached, hull_collision) = (
                has(EpisodeEvent::WAYPOINT_REACHED),
                has(EpisodeEvent::COLLISION),
            );
            let beacon_progress_m = match &mut self.beacon {
                Some(b) => b.progress_until(stamp, &events, &mut self.common).await,
                None => 0.0,
            };
            ranges.clear();
            ranges.extend(scan.ranges.iter().map(|&r| f64::from(r)));
            let step = ObstacleStep {
                ranges: &ranges,
                max_range_m: f64::from(scan.range_max),
                surge_m_s: surge,
                sway_m_s: sway,
                yaw_rate_rad_s: yaw_rate,
                waypoint_reached,
                hull_collision,
                beacon_progress_m,
            };
            match obstacle_reward(&self.params, &step) {
                Ok(terms) => {
                    self.common.accept(self.scans.topic());
                    self.common.publish(terms.to_msg(scan.header.clone()))?;
                }
                Err(e) => self.common.reject(self.scans.topic(), &e),
            }
        }
    }
}

/// beacon/relative, folded into the range closed between scans (the approach term).
struct BeaconFixes {
    sub: Subscriber<PointStamped>,
    /// beacon/progress: the stamps of the poses the receiver has handled, fix or not.
    progress: Latest<Header>,
    /// Fixes received and not yet folded: (stamp ns, range m).
    pending: Vec<(u64, f64)>,
    /// Stamp of the newest fix received, ns.
    newest_ns: Option<u64>,
    approach: Approach,
    missing: Throttle,
}

/// No fix for this long (stamps) is warned about: the approach term is 0 meanwhile.
const BEACON_SILENCE_NS: u64 = 2_000_000_000;

fn stamp_ns(t: Time) -> u64 {
    t.to_nanos().max(0) as u64
}

impl BeaconFixes {
    /// The range closed by the fixes stamped at or before `stamp`, folded in stamp
    /// order with this scan's `events` (a RESET drops the old episode's progress, a
    /// WAYPOINT_REACHED starts a new leg). Waits up to `sync_wait_s` for the fix of
    /// `stamp` itself, as the trainer counts it in that step: until beacon/progress
    /// reaches `stamp` (a dropout then costs no wait), or for a receiver that does not
    /// tell its progress, until a fix that new comes. One that comes later is counted
    /// at the next scan.
    async fn progress_until(
        &mut self,
        stamp: Time,
        events: &[EpisodeEvent],
        common: &mut Common,
    ) -> f64 {
        let t = stamp_ns(stamp);
        let wait = common.twist.wait;
        for e in self.progress.reach_if_heard(stamp, wait).await {
            common.skip(&e);
        }
        let deadline = Instant::now() + wait;
        while self.progress.newest().is_none() && self.newest_ns.is_none_or(|n| n < t) {
            let got = match self.sub.try_recv() {
                Ok(None) => {
                    let left = deadline.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        break;
                    }
                    self.sub.recv_timeout(left).await
                }
                other => other,
            };
            match got {
                Ok(Some(m)) => self.offer(&m, common),
                Ok(None) => break,
                Err(e) => common.skip(&e),
            }
        }
        while let Ok(Some(m)) = self.sub.try_recv() {
            self.offer(&m, common);
        }
        if self.newest_ns.is_none_or(|n| n + BEACON_SILENCE_NS < t) {
            if let Some(n) = self.missing.hit() {
                log::warn!(
                    "{}: no beacon fix in the 2 s before stamp {stamp:?}; approach term 0 until one comes{}",
                    self.sub.topic(),
                    held_back(n)
                );
            }
        } else if self.missing.clear() {
            log::info!("{}: fixes again", self.sub.topic());
        }
        self.pending.sort_by_key(|f| f.0);
        let split = self.pending.partition_point(|f| f.0 <= t);
        let mut fixes = self.pending.drain(..split).peekable();
        for e in events {
            let te = stamp_ns(e.header.stamp);
            while let Some((s, r)) = fixes.next_if(|f| f.0 < te) {
                self.approach.fix(s, r);
            }
            match e.kind {
                EpisodeEvent::RESET => self.approach.reset(te),
                EpisodeEvent::WAYPOINT_REACHED => self.approach.retarget(te),
                _ => {}
            }
        }
        for (s, r) in fixes {
            self.approach.fix(s, r);
        }
        self.approach.take()
    }

    /// Holds a fix for folding; a non-finite one is warned about.
    fn offer(&mut self, m: &PointStamped, common: &mut Common) {
        let range = m.point.x.hypot(m.point.y);
        if !range.is_finite() {
            common.skip(&format!(
                "{}: beacon fix at range {range} m",
                self.sub.topic()
            ));
            return;
        }
        let s = stamp_ns(m.header.stamp);
        self.pending.push((s, range));
        self.newest_ns = Some(self.newest_ns.map_or(s, |n| n.max(s)));
    }
}
