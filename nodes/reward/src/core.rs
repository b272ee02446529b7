//! reward_node's behaviour without DDS: which twist, events and beacon fixes a sensor
//! message's reward is computed with, and when no reward is given instead. Time is
//! injected as in `auv_policy::core`: inputs are recorded with their arrival instant
//! (`on_<input>`), [`RewardCore::poll`] computes what is due and returns what to
//! publish and log, [`RewardCore::next_deadline`] and [`RewardCore::awaited`] say when
//! and for what to wake. The rules are the reward table of docs/architecture.md.

use crate::progress::Progress;
use crate::reward::approach::Approach;
use crate::reward::obstacle::{ObstacleRewardParams, ObstacleStep, obstacle_reward};
use crate::reward::pipeline::PipelineReward;
use crate::{ConfigError, Extraction, Extractor, RewardConfig, overlay};
use auv_msgs::auv::{CenterLine, EpisodeEvent, Reward};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cola2_msgs::NavSts;
use auv_msgs::geometry_msgs::{PointStamped, TwistStamped};
use auv_msgs::image::ImageView;
use auv_msgs::sensor_frame::SensorFrame;
use auv_msgs::sensor_msgs::Image;
use auv_msgs::std_msgs::Header;
use auv_timing::dvl::DvlHold;
use auv_timing::{EventQueue, Recent, SYNC_HISTORY, Throttle, held_back};
use std::time::{Duration, Instant};

/// How often a repeating warning is repeated.
pub const WARN_PERIOD: Duration = Duration::from_secs(5);
/// No fix for this long (stamps) is warned about: the approach term is 0 meanwhile.
const BEACON_SILENCE_NS: u64 = 2_000_000_000;

/// The node's parameters that decide behaviour.
#[derive(Debug, Clone)]
pub struct Settings {
    /// A twist further than this from a sensor stamp is stale: no reward.
    pub twist_timeout: Duration,
    /// How long a reward waits for the twist of its sensor message's stamp (and the
    /// beacon's progress or fix) before using what it has.
    pub sync_wait: Duration,
    /// Pipeline mode: publish the debug overlay.
    pub debug_image: bool,
    /// Wall time between progress lines; `None`: none.
    pub progress_period: Option<Duration>,
}

/// reward_node's parameter defaults (its `--help` shows them).
impl Default for Settings {
    fn default() -> Settings {
        Settings {
            twist_timeout: Duration::from_millis(500),
            sync_wait: Duration::from_millis(50),
            debug_image: false,
            progress_period: None,
        }
    }
}

/// The names inputs are reported by (the node's resolved topics).
#[derive(Debug, Clone)]
pub struct Topics {
    pub sensor: String,
    pub twist: String,
    pub beacon: String,
}

impl Topics {
    /// reward_node's topic names, relative to its namespace, for its mode.
    pub fn relative(pipeline: bool) -> Topics {
        Topics {
            sensor: if pipeline {
                "camera/image_raw"
            } else {
                "sonar/scan"
            }
            .to_owned(),
            twist: "dvl/twist".to_owned(),
            beacon: "beacon/relative".to_owned(),
        }
    }
}

/// An input a reward can wait for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Input {
    Twist,
    BeaconProgress,
    /// A receiver that does not tell its progress: its fix of the scan's stamp.
    BeaconFix,
}

/// What the node does after a poll, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum Output {
    Reward(Reward),
    CenterLine(CenterLine),
    DebugImage(Image),
    /// On episode/events (PIPELINE_LOST).
    Event(EpisodeEvent),
    Log(log::Level, String),
}

/// The task's own state.
enum Task {
    Pipeline {
        extractor: Box<Extractor>,
        reward: PipelineReward,
        episode_id: u32,
        extraction: Box<Extraction>,
    },
    Obstacle {
        params: ObstacleRewardParams,
        /// The beacon fixes, when the approach term is on.
        beacon: Option<Box<BeaconFixes>>,
    },
}

/// A sensor message taken, waiting for its twist (and beacon input).
struct Pending {
    sensor: SensorFrame,
    header: Header,
    deadline: Instant,
}

/// beacon/relative, folded into the range closed between scans (the approach term).
struct BeaconFixes {
    /// beacon/progress: the stamps of the poses the receiver has handled, fix or not.
    progress: Recent<Header>,
    /// Fixes received and not yet folded: (stamp ns, range m).
    pending: Vec<(u64, f64)>,
    /// Stamp of the newest fix received, ns.
    newest_ns: Option<u64>,
    approach: Approach,
    missing: Throttle,
}

fn stamp_ns(t: Time) -> u64 {
    t.to_nanos().max(0) as u64
}

/// reward_node as a state machine.
pub struct RewardCore {
    task: Task,
    settings: Settings,
    topics: Topics,
    twist: Recent<TwistStamped>,
    /// The last DVL velocity with bottom lock, for pings without.
    dvl: DvlHold,
    events: EventQueue,
    pending: Option<Pending>,
    progress: Progress,
    bad_input: Throttle,
    stale: Throttle,
    overlay_rgb: Vec<u8>,
    out: Vec<Output>,
}

impl RewardCore {
    /// Pipeline mode (eq. 7): a centre line and a reward per camera frame.
    pub fn pipeline(
        config: &RewardConfig,
        settings: Settings,
        topics: Topics,
        now: Instant,
    ) -> Result<RewardCore, ConfigError> {
        let task = Task::Pipeline {
            extractor: Box::new(Extractor::new(config.extractor.clone())?),
            reward: PipelineReward::new(config.pipeline.clone())?,
            episode_id: 0,
            extraction: Box::default(),
        };
        Ok(RewardCore::with(task, settings, topics, now))
    }

    /// Obstacle mode (eq. 5-6): a reward per sonar scan; with the approach term when
    /// `obstacle.approach_per_m` > 0.
    pub fn obstacle(
        config: &RewardConfig,
        settings: Settings,
        topics: Topics,
        now: Instant,
    ) -> Self {
        let beacon = (config.obstacle.approach_per_m > 0.0).then(|| {
            Box::new(BeaconFixes {
                progress: Recent::new(1),
                pending: Vec::new(),
                newest_ns: None,
                approach: Approach::new(),
                missing: Throttle::new(WARN_PERIOD),
            })
        });
        let task = Task::Obstacle {
            params: config.obstacle.clone(),
            beacon,
        };
        RewardCore::with(task, settings, topics, now)
    }

    fn with(task: Task, settings: Settings, topics: Topics, now: Instant) -> RewardCore {
        RewardCore {
            task,
            progress: Progress::new(settings.progress_period, now),
            settings,
            topics,
            twist: Recent::new(SYNC_HISTORY),
            dvl: DvlHold::default(),
            events: EventQueue::new(),
            pending: None,
            bad_input: Throttle::new(WARN_PERIOD),
            stale: Throttle::new(WARN_PERIOD),
            overlay_rgb: Vec::new(),
            out: Vec::new(),
        }
    }

    /// Whether beacon/relative and beacon/progress are read (the approach term).
    pub fn wants_beacon(&self) -> bool {
        matches!(
            &self.task,
            Task::Obstacle {
                beacon: Some(_),
                ..
            }
        )
    }

    pub fn on_twist(&mut self, m: TwistStamped, now: Instant) {
        self.twist.offer(m, now);
    }

    /// COLA2's navigator/navigation, in place of dvl/twist: its body velocities and
    /// rates as the twist.
    pub fn on_navigation(&mut self, m: &NavSts, now: Instant) {
        self.on_twist(m.twist_flu(), now);
    }

    /// An episode event: counted in the progress line at once, applied at the sensor
    /// message of its stamp.
    pub fn on_event(&mut self, e: EpisodeEvent) {
        self.progress.event(&e);
        self.events.push(e);
    }

    /// A beacon fix (approach term); a non-finite one is warned about.
    pub fn on_beacon_fix(&mut self, m: PointStamped, now: Instant) {
        let Task::Obstacle {
            beacon: Some(b), ..
        } = &mut self.task
        else {
            return;
        };
        let range = m.point.x.hypot(m.point.y);
        if !range.is_finite() {
            let why = format!("{}: beacon fix at range {range} m", self.topics.beacon);
            return self.on_bad_input(&why, now);
        }
        let s = stamp_ns(m.header.stamp);
        b.pending.push((s, range));
        b.newest_ns = Some(b.newest_ns.map_or(s, |n| n.max(s)));
    }

    pub fn on_beacon_progress(&mut self, h: Header, now: Instant) {
        if let Task::Obstacle {
            beacon: Some(b), ..
        } = &mut self.task
        {
            b.progress.offer(h, now);
        }
    }

    /// A message that could not be decoded: warned about (rate limited), skipped.
    pub fn on_bad_input(&mut self, why: &dyn std::fmt::Display, now: Instant) {
        if let Some(n) = self.bad_input.hit_at(now) {
            self.log(
                log::Level::Warn,
                format!("{why}; message skipped{}", held_back(n)),
            );
        }
    }

    /// A sensor message arrived at `now`. A camera frame's centre line is extracted
    /// and published at once; the reward waits for the twist of its stamp (a reward
    /// still waiting is given first, with what it has).
    pub fn on_sensor(&mut self, sensor: SensorFrame, now: Instant) {
        if self.pending.is_some() {
            self.finish(now);
        }
        let header = sensor.header().clone();
        if let SensorFrame::Image(image) = &sensor
            && !self.extract(image, now)
        {
            return;
        }
        self.pending = Some(Pending {
            sensor,
            header,
            deadline: now + self.settings.sync_wait,
        });
    }

    /// The input the waiting reward needs next: the twist of its stamp; with the
    /// approach term, the receiver's progress to it once heard, or else its fix of
    /// that stamp.
    pub fn awaited(&self) -> Option<Input> {
        let p = self.pending.as_ref()?;
        let stamp = p.header.stamp;
        if !self.twist.reached(stamp) {
            return Some(Input::Twist);
        }
        let Task::Obstacle {
            beacon: Some(b), ..
        } = &self.task
        else {
            return None;
        };
        if b.progress.newest().is_some() {
            (!b.progress.reached(stamp)).then_some(Input::BeaconProgress)
        } else {
            b.newest_ns
                .is_none_or(|n| n < stamp_ns(stamp))
                .then_some(Input::BeaconFix)
        }
    }

    /// When to poll next at the latest: the waiting reward's deadline.
    pub fn next_deadline(&self) -> Option<Instant> {
        self.pending.as_ref().map(|p| p.deadline)
    }

    /// Gives the waiting reward once its inputs are in or its deadline has passed.
    pub fn poll(&mut self, now: Instant) -> Vec<Output> {
        if self
            .pending
            .as_ref()
            .is_some_and(|p| self.awaited().is_none() || now >= p.deadline)
        {
            self.finish(now);
        }
        std::mem::take(&mut self.out)
    }

    /// Pipeline mode: events due, the frame decoded and its centre line extracted
    /// and published; false when the frame cannot be used.
    fn extract(&mut self, image: &Image, now: Instant) -> bool {
        let Task::Pipeline {
            extractor,
            reward,
            episode_id,
            extraction,
        } = &mut self.task
        else {
            return false;
        };
        for e in self.events.take_due(image.header.stamp) {
            if e.kind == EpisodeEvent::RESET {
                reward.reset();
                *episode_id = e.episode_id;
            }
        }
        let view = match ImageView::of(image) {
            Ok(v) => v,
            Err(e) => {
                self.reject(&e, now);
                return false;
            }
        };
        if self.bad_input.clear() {
            let line = format!("{}: usable input again", self.topics.sensor);
            self.out.push(Output::Log(log::Level::Info, line));
        }
        extractor.extract(&view, extraction);
        let c = &extraction.centre;
        self.out.push(Output::CenterLine(CenterLine {
            header: image.header.clone(),
            detected: c.detected,
            rho: c.rho,
            theta: c.theta,
            distance_to_center: c.distance_to_centre,
            num_lines: c.num_lines as u32,
        }));
        if self.settings.debug_image {
            overlay::draw(extractor.grey(), extraction, &mut self.overlay_rgb);
            self.out.push(Output::DebugImage(Image {
                header: image.header.clone(),
                height: extraction.height as u32,
                width: extraction.width as u32,
                encoding: "rgb8".to_owned(),
                is_bigendian: 0,
                step: 3 * extraction.width as u32,
                data: self.overlay_rgb.clone(),
            }));
        }
        true
    }

    /// The waiting sensor message's reward, or none and why.
    fn finish(&mut self, now: Instant) {
        let Some(Pending { sensor, header, .. }) = self.pending.take() else {
            return;
        };
        if self.events.resets_by(header.stamp) {
            self.dvl.reset();
        }
        let Some((surge, sway, yaw_rate)) = self.twist_at(header.stamp, now) else {
            return;
        };
        let terms = match (&mut self.task, &sensor) {
            (
                Task::Pipeline {
                    reward,
                    episode_id,
                    extraction,
                    ..
                },
                SensorFrame::Image(_),
            ) => {
                let outcome = match reward.step(
                    &extraction.centre,
                    extraction.width,
                    extraction.height,
                    surge,
                ) {
                    Ok(o) => o,
                    Err(e) => {
                        let twist = self.topics.twist.clone();
                        return self.reject_topic(&twist, &e, now);
                    }
                };
                let c = &extraction.centre;
                self.progress.frame(c.detected.then_some(c.heading));
                if outcome.lost {
                    let stamp = header.stamp;
                    let line = format!("pipeline lost at {stamp} (episode {episode_id})");
                    let lost = EpisodeEvent {
                        header: header.clone(),
                        kind: EpisodeEvent::PIPELINE_LOST,
                        waypoint_index: 0,
                        episode_id: *episode_id,
                    };
                    self.publish(outcome.terms.to_msg(header), now);
                    self.log(log::Level::Warn, line);
                    self.out.push(Output::Event(lost));
                    return;
                }
                outcome.terms
            }
            (Task::Obstacle { params, beacon }, SensorFrame::Scan(scan)) => {
                let events = self.events.take_due(header.stamp);
                let has = |kind: u8| events.iter().any(|e| e.kind == kind);
                let beacon_progress_m = match beacon {
                    Some(b) => {
                        let (closed, line) =
                            b.fold(header.stamp, &events, &self.topics.beacon, now);
                        if let Some(line) = line {
                            self.out.push(line);
                        }
                        closed
                    }
                    None => 0.0,
                };
                let ranges: Vec<f64> = scan.ranges.iter().map(|&r| f64::from(r)).collect();
                let step = ObstacleStep {
                    ranges: &ranges,
                    max_range_m: f64::from(scan.range_max),
                    surge_m_s: surge,
                    sway_m_s: sway,
                    yaw_rate_rad_s: yaw_rate,
                    waypoint_reached: has(EpisodeEvent::WAYPOINT_REACHED),
                    hull_collision: has(EpisodeEvent::COLLISION),
                    beacon_progress_m,
                };
                match obstacle_reward(params, &step) {
                    Ok(terms) => {
                        self.accept();
                        terms
                    }
                    Err(e) => return self.reject(&e, now),
                }
            }
            _ => return,
        };
        self.publish(terms.to_msg(header), now);
    }

    /// The velocities at `stamp`: the held twist stamped closest to it, if within
    /// the timeout, with the DVL's surge and sway through its hold of pings without
    /// bottom lock (none once that runs out).
    fn twist_at(&mut self, stamp: Time, now: Instant) -> Option<(f64, f64, f64)> {
        match self.twist.closest(stamp, self.settings.twist_timeout) {
            Some(t) => {
                let v = match self.dvl.of_twist(t) {
                    Ok([surge, sway]) => (surge, sway, t.twist.angular.z),
                    Err(lost) => {
                        if let Some(n) = self.stale.hit_at(now) {
                            let why = lost.describe(&self.topics.twist);
                            self.log(
                                log::Level::Warn,
                                format!("{why}; no reward{}", held_back(n)),
                            );
                        }
                        return None;
                    }
                };
                if self.stale.clear() {
                    let line = format!("{}: fresh again", self.topics.twist);
                    self.log(log::Level::Info, line);
                }
                Some(v)
            }
            None => {
                if let Some(n) = self.stale.hit_at(now) {
                    let last = self.twist.newest().map_or("none yet".to_owned(), |t| {
                        format!("last at {}", t.header.stamp)
                    });
                    let line = format!(
                        "{}: no twist within {} ms of stamp {stamp} ({last}); no reward{}",
                        self.topics.twist,
                        self.settings.twist_timeout.as_millis(),
                        held_back(n)
                    );
                    self.log(log::Level::Warn, line);
                }
                None
            }
        }
    }

    /// Publishes a reward and counts it in the progress line.
    fn publish(&mut self, reward: Reward, now: Instant) {
        if let Some(line) = self.progress.reward(reward.header.stamp, reward.total, now) {
            self.log(log::Level::Info, line);
        }
        self.out.push(Output::Reward(reward));
    }

    /// A bad sensor message: warned about (rate limited), no reward.
    fn reject(&mut self, why: &dyn std::fmt::Display, now: Instant) {
        let topic = self.topics.sensor.clone();
        self.reject_topic(&topic, why, now);
    }

    fn reject_topic(&mut self, topic: &str, why: &dyn std::fmt::Display, now: Instant) {
        if let Some(n) = self.bad_input.hit_at(now) {
            self.log(
                log::Level::Warn,
                format!("{topic}: {why}; no reward for it{}", held_back(n)),
            );
        }
    }

    fn accept(&mut self) {
        if self.bad_input.clear() {
            let line = format!("{}: usable input again", self.topics.sensor);
            self.log(log::Level::Info, line);
        }
    }

    fn log(&mut self, level: log::Level, line: String) {
        self.out.push(Output::Log(level, line));
    }
}

impl BeaconFixes {
    /// The range closed by the fixes stamped at or before `stamp`, folded in stamp
    /// order with this scan's `events` (a RESET drops the old episode's progress, a
    /// WAYPOINT_REACHED starts a new leg); a later fix is counted at the next scan.
    /// With the silence warning or its end, if one is due.
    fn fold(
        &mut self,
        stamp: Time,
        events: &[EpisodeEvent],
        topic: &str,
        now: Instant,
    ) -> (f64, Option<Output>) {
        let t = stamp_ns(stamp);
        let line = if self.newest_ns.is_none_or(|n| n + BEACON_SILENCE_NS < t) {
            self.missing.hit_at(now).map(|n| {
                Output::Log(
                    log::Level::Warn,
                    format!(
                        "{topic}: no beacon fix in the 2 s before stamp {stamp:?}; approach term 0 \
                         until one comes{}",
                        held_back(n)
                    ),
                )
            })
        } else if self.missing.clear() {
            Some(Output::Log(
                log::Level::Info,
                format!("{topic}: fixes again"),
            ))
        } else {
            None
        };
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
        (self.approach.take(), line)
    }
}
