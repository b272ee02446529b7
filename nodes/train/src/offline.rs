//! Training data from recorded bags: the decisions policy_node published on
//! policy/step (normalised observation, action, log-probability), each paired with the
//! reward of the step it led to and cut into episodes by episode/events, in the
//! layout of an online rollout of one environment.
//!
//! Pairing, as the graph stamps things: a decision carries the stamp of its
//! observation t_k; the reward of the step it caused is the first reward stamped after
//! t_k (stamped with the next observation, t_{k+1}); the events stamped in
//! (t_k, t_{k+1}] say how that step ended. A decision with no reward before the next
//! one (a dropped message, a recorder started late) is left out and the data is cut
//! there as a time limit would cut it, so no advantage flows across the gap. A time
//! limit bootstraps from the value of its own observation (the final one is the
//! decision girona_sim's held step gets, which belongs to no episode and is left out).

use crate::config::VALIDATION_SEED_FLOOR;
use crate::rollout::{Policy, Rollout};
use auv_bag::BagReader;
use auv_msgs::RosMessage;
use auv_msgs::auv::{EpisodeEvent, PolicyStep, Reward};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::sensor_msgs::{Imu, LaserScan};
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::{Float64MultiArray, Header};
use auv_policy::contract::{EncoderMeta, ModelMeta};
use auv_policy::decision::{action_for, gaussian_log_prob};
use auv_policy::encoder::{Guidance, ObstacleEncoder, normalize_observation};
use auv_policy::navigation::motion_of_messages;
use auv_policy::target::{Retarget, Target};
use auv_sim::Ending;
use auv_sim::world::episode_seed;
use auv_timing::dvl::DvlHold;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

/// Bags that cannot be trained from.
#[derive(Debug, thiserror::Error)]
pub enum OfflineError {
    #[error("{path}: {source}")]
    Bag {
        path: PathBuf,
        source: auv_bag::BagError,
    },
    #[error("{path}: no {type_name} topic{hint}; found: {found}")]
    MissingTopic {
        path: PathBuf,
        type_name: &'static str,
        hint: &'static str,
        found: String,
    },
    #[error(
        "{path}: {type_name} is recorded on several topics ({topics}); record one vehicle per bag"
    )]
    SeveralTopics {
        path: PathBuf,
        type_name: &'static str,
        topics: String,
    },
    #[error("{path}: two decisions stamped {stamp_s:.3} s: record one simulator run per bag")]
    DuplicateStamp { path: PathBuf, stamp_s: f64 },
    #[error(
        "{path}: the decision at {stamp_s:.3} s has {what} of {found} values, the model takes {expected}: \
         the bag was recorded with another kind of model"
    )]
    Shape {
        path: PathBuf,
        stamp_s: f64,
        what: &'static str,
        found: usize,
        expected: usize,
    },
    #[error("{0}: no decision in the bag could be paired with a reward")]
    Empty(PathBuf),
    #[error(
        "{path}: its episodes are seeded {first} to {last} (metadata.yaml custom_data auv.seed), \
         inside the validation and evaluation seeds (from 2^39 = {floor}); training on them \
         would report figures on episodes it learnt from. Record training bags below 2^39 \
         (obstacle_avoidance.sh --seed 5000 --stochastic --record DIR)"
    )]
    EvaluationSeeds {
        path: PathBuf,
        first: u64,
        last: u64,
        floor: u64,
    },
    #[error("{path}: metadata.yaml custom_data auv.seed is {value:?}, not a seed (an integer)")]
    SeedNotANumber { path: PathBuf, value: String },
    #[error("decisions can only be rebuilt from sensors for obstacle models")]
    Task,
    #[error(
        "decisions of a beacon model cannot be rebuilt from sensors: record its policy/step topic"
    )]
    Beacon,
    #[error(
        "the model's action mapping leaves an action without effect: commands cannot be turned back into actions"
    )]
    SingularMapping,
}

/// An episode as the bag shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct BagEpisode {
    pub bag: String,
    /// How it ended; `None` when the bag stops before it does.
    pub ending: Option<Ending>,
    /// Whether its RESET is in the bag (else the bag starts during it).
    pub started_in_bag: bool,
    pub steps: u32,
    /// Sum of the recorded rewards.
    pub return_: f64,
    pub waypoints_reached: u32,
}

/// What the bags held, summed up.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BagSummary {
    pub transitions: usize,
    /// Episodes with their start and end in the bags.
    pub episodes: usize,
    pub success_rate: f64,
    pub collision_rate: f64,
    pub timeout_rate: f64,
    pub mean_return: f64,
    pub mean_waypoints: f64,
}

/// What was found in the bags, for the user before training starts.
#[derive(Debug, Clone, Serialize)]
pub struct OfflineReport {
    pub summary: BagSummary,
    /// Decisions per model id.
    pub model_ids: Vec<(String, usize)>,
    pub problems: Vec<String>,
    /// Mean |recorded log-prob - log-prob under the starting network| of the recorded
    /// actions: about 0 when the bags were recorded by the `init` model.
    pub log_prob_gap: f64,
}

impl OfflineReport {
    /// The report of `data` checked against `policy`.
    pub fn of(data: &OfflineData, policy: &impl Policy) -> OfflineReport {
        OfflineReport {
            summary: data.summary(),
            model_ids: data
                .model_ids
                .iter()
                .map(|(k, v)| (k.clone(), *v))
                .collect(),
            problems: data.problems.clone(),
            log_prob_gap: data.log_prob_gap(policy),
        }
    }
}

/// The transitions of a set of bags, in order, one environment.
#[derive(Debug, Clone, Default)]
pub struct OfflineData {
    pub sensor_len: usize,
    pub motion_len: usize,
    pub actions_len: usize,
    /// Normalised observations as recorded, [n, len].
    pub sensor: Vec<f32>,
    pub motion: Vec<f32>,
    pub actions: Vec<f32>,
    /// Log-probabilities of the recorded actions under the policy that chose them.
    pub log_probs: Vec<f32>,
    /// Rewards as recorded (unscaled).
    pub rewards: Vec<f32>,
    /// A collision or the last waypoint ended the episode here.
    pub terminal: Vec<bool>,
    /// The data is cut here (time limit, gap, end of a bag): bootstrapped.
    pub truncated: Vec<bool>,
    pub episodes: Vec<BagEpisode>,
    /// Decisions per model id.
    pub model_ids: BTreeMap<String, usize>,
    /// Damage and gaps found, each once with a count.
    pub problems: Vec<String>,
}

/// Sizes the model being trained takes.
#[derive(Debug, Clone, Copy)]
pub struct Shapes {
    pub sensor: usize,
    pub motion: usize,
    pub actions: usize,
}

/// Messages of one bag, sorted by stamp (setpoints by receive time: they may carry no
/// stamp).
#[derive(Default)]
struct Recorded {
    steps: Vec<(i64, PolicyStep)>,
    rewards: Vec<(i64, f32)>,
    events: Vec<(i64, EpisodeEvent)>,
    /// (stamp, receive time, ranges) of sonar/scan.
    scans: Vec<(i64, u64, Vec<f32>)>,
    twists: Vec<(i64, TwistStamped)>,
    imus: Vec<(i64, Imu)>,
    setpoints: Vec<(u64, Setpoints)>,
    topics: BTreeMap<String, BTreeSet<String>>,
    undecodable: BTreeMap<String, (usize, String)>,
    problems: Vec<String>,
}

/// Topic name endings of the raw inputs a decision is rebuilt from.
const SONAR: &str = "sonar/scan";
const TWIST: &str = "dvl/twist";
const IMU: &str = "imu/data";
const SETPOINTS: &str = "thrusters/setpoints";

/// Refuses a bag whose episodes were seeded at validation or evaluation seeds, as
/// its metadata's `auv.seed` (girona_sim's seed, noted by the graph scripts) and its
/// episode ids tell. A bag that does not say (a vehicle's) has no simulator seeds.
fn check_seeds(
    path: &Path,
    reader: &BagReader,
    events: &[(i64, EpisodeEvent)],
) -> Result<(), OfflineError> {
    let Some(value) = (reader.metadata())
        .and_then(|m| m.custom_data.as_ref())
        .and_then(|d| d.get("auv.seed"))
    else {
        return Ok(());
    };
    let seed: u64 = value
        .trim()
        .parse()
        .map_err(|_| OfflineError::SeedNotANumber {
            path: path.to_owned(),
            value: value.clone(),
        })?;
    let ids = events.iter().map(|(_, e)| e.episode_id);
    let (Some(lo), Some(hi)) = (ids.clone().min(), ids.max()) else {
        return Ok(());
    };
    let (first, last) = (episode_seed(seed, lo), episode_seed(seed, hi));
    // A seed that wrapped round past u64::MAX is no training seed either.
    if last >= VALIDATION_SEED_FLOOR || last < first {
        return Err(OfflineError::EvaluationSeeds {
            path: path.to_owned(),
            first,
            last,
            floor: VALIDATION_SEED_FLOOR,
        });
    }
    Ok(())
}

/// Reads a bag; `sensors`: a bag without policy/step may instead have the raw
/// inputs and commands its decisions are rebuilt from.
fn read_bag(path: &Path, sensors: bool) -> Result<Recorded, OfflineError> {
    let bag_error = |source| OfflineError::Bag {
        path: path.to_owned(),
        source,
    };
    let reader = BagReader::open(path).map_err(bag_error)?;
    let mut r = Recorded::default();
    let report = reader
        .read(|m| {
            r.topics
                .entry(m.type_name().to_owned())
                .or_default()
                .insert(m.topic().to_owned());
            let mut fail = |e: cdr::CdrError| {
                let entry = r
                    .undecodable
                    .entry(m.topic().to_owned())
                    .or_insert_with(|| (0, format!("{}: {e}", m.location())));
                entry.0 += 1;
            };
            match m.type_name() {
                PolicyStep::TYPE_NAME => match cdr::decode::<PolicyStep>(m.data) {
                    Ok(s) => r.steps.push((s.header.stamp.to_nanos(), s)),
                    Err(e) => fail(e),
                },
                Reward::TYPE_NAME => match cdr::decode::<Reward>(m.data) {
                    Ok(w) => r.rewards.push((w.header.stamp.to_nanos(), w.total as f32)),
                    Err(e) => fail(e),
                },
                EpisodeEvent::TYPE_NAME => match cdr::decode::<EpisodeEvent>(m.data) {
                    Ok(e) => r.events.push((e.header.stamp.to_nanos(), e)),
                    Err(e) => fail(e),
                },
                LaserScan::TYPE_NAME if m.topic().ends_with(SONAR) => {
                    match cdr::decode::<LaserScan>(m.data) {
                        Ok(s) => r
                            .scans
                            .push((s.header.stamp.to_nanos(), m.log_time_ns, s.ranges)),
                        Err(e) => fail(e),
                    }
                }
                TwistStamped::TYPE_NAME if m.topic().ends_with(TWIST) => {
                    match cdr::decode::<TwistStamped>(m.data) {
                        Ok(t) => r.twists.push((t.header.stamp.to_nanos(), t)),
                        Err(e) => fail(e),
                    }
                }
                Imu::TYPE_NAME if m.topic().ends_with(IMU) => match cdr::decode::<Imu>(m.data) {
                    Ok(i) => r.imus.push((i.header.stamp.to_nanos(), i)),
                    Err(e) => fail(e),
                },
                Float64MultiArray::TYPE_NAME if m.topic().ends_with(SETPOINTS) => {
                    match cdr::decode::<Float64MultiArray>(m.data) {
                        Ok(a) => r.setpoints.push((m.log_time_ns, Setpoints::from_msg(&a))),
                        Err(e) => fail(e),
                    }
                }
                _ => {}
            }
            ControlFlow::Continue(())
        })
        .map_err(bag_error)?;
    let found = || {
        r.topics
            .iter()
            .map(|(t, topics)| {
                format!(
                    "{} ({t})",
                    topics.iter().cloned().collect::<Vec<_>>().join(", ")
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    };
    let rebuilt = sensors && !r.topics.contains_key(PolicyStep::TYPE_NAME);
    let mut needed = vec![
        (
            Reward::TYPE_NAME,
            " (record reward: reward_node publishes it)",
        ),
        (
            EpisodeEvent::TYPE_NAME,
            " (record episode/events: girona_sim publishes it)",
        ),
    ];
    if !rebuilt {
        needed.insert(
            0,
            (
                PolicyStep::TYPE_NAME,
                " (record policy/step: policy_node publishes it)",
            ),
        );
    }
    let missing = |type_name, hint| OfflineError::MissingTopic {
        path: path.to_owned(),
        type_name,
        hint,
        found: found(),
    };
    for (type_name, hint) in needed {
        match r.topics.get(type_name) {
            None => return Err(missing(type_name, hint)),
            Some(t) if t.len() > 1 => {
                return Err(OfflineError::SeveralTopics {
                    path: path.to_owned(),
                    type_name,
                    topics: t.iter().cloned().collect::<Vec<_>>().join(", "),
                });
            }
            Some(_) => {}
        }
    }
    check_seeds(path, &reader, &r.events)?;
    if rebuilt {
        let raw = " (without policy/step, decisions are rebuilt from sonar/scan, dvl/twist, imu/data and thrusters/setpoints)";
        let inputs = [
            (
                "sensor_msgs/msg/LaserScan on .../sonar/scan",
                r.scans.is_empty(),
            ),
            (
                "geometry_msgs/msg/TwistStamped on .../dvl/twist",
                r.twists.is_empty(),
            ),
            ("sensor_msgs/msg/Imu on .../imu/data", r.imus.is_empty()),
            (
                "std_msgs/msg/Float64MultiArray on .../thrusters/setpoints",
                r.setpoints.is_empty(),
            ),
        ];
        if let Some((type_name, _)) = inputs.into_iter().find(|i| i.1) {
            return Err(missing(type_name, raw));
        }
    }
    r.steps.sort_by_key(|s| s.0);
    r.rewards.sort_by_key(|s| s.0);
    r.events.sort_by_key(|s| s.0);
    r.scans.sort_by_key(|s| s.0);
    r.twists.sort_by_key(|s| s.0);
    r.imus.sort_by_key(|s| s.0);
    r.setpoints.sort_by_key(|s| s.0);
    if let Some(w) = r.steps.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(OfflineError::DuplicateStamp {
            path: path.to_owned(),
            stamp_s: w[0].0 as f64 * 1e-9,
        });
    }
    r.problems = report.problems.iter().map(|p| p.to_string()).collect();
    for (topic, (count, first)) in std::mem::take(&mut r.undecodable) {
        r.problems.push(format!(
            "{topic}: {count} messages could not be decoded (first: {first}); left out"
        ));
    }
    Ok(r)
}

/// The newest message stamped at most `within` before `t` (or at `t`).
fn at_or_before<T>(list: &[(i64, T)], t: i64, within: i64) -> Option<&T> {
    let i = list.partition_point(|x| x.0 <= t);
    list[..i].last().filter(|x| t - x.0 <= within).map(|x| &x.1)
}

/// The decisions of a bag without policy/step, rebuilt as policy_node would have seen
/// them: each scan with the twist and IMU of its stamp, encoded and normalised for
/// `model`, the waypoint tracked from the events, and as action the least-squares
/// preimage of the commands that answered it (stamped with the scan in lockstep, else
/// the last received before the next scan). Log-probabilities are unknown (0).
fn rebuild_decisions(r: &mut Recorded, model: &ModelMeta) -> Result<(), OfflineError> {
    let EncoderMeta::Obstacle(meta) = &model.encoder else {
        return Err(OfflineError::Task);
    };
    if meta.beacon.is_some() {
        return Err(OfflineError::Beacon);
    }
    let encoder = ObstacleEncoder::new(meta.clone());
    let stamped: BTreeMap<i64, &[f64]> = r
        .setpoints
        .iter()
        .filter_map(|(_, s)| Some((s.stamp?.to_nanos(), s.values.as_slice())))
        .collect();
    const WITHIN_NS: i64 = 100_000_000;
    let (mut target, mut next_event) = (Target::new(meta.waypoints), 0usize);
    let (mut missing, mut unencodable) = (0usize, 0usize);
    let (mut sensor, mut motion) = (Vec::new(), Vec::new());
    let mut dvl = DvlHold::default();
    for (k, (t, log, ranges)) in r.scans.iter().enumerate() {
        while let Some((_, e)) = r.events.get(next_event).filter(|e| e.0 <= *t) {
            if target.apply(e.kind, e.waypoint_index) == Some(Retarget::NewEpisode) {
                dvl.reset();
            }
            next_event += 1;
        }
        let next_log = r.scans.get(k + 1).map_or(u64::MAX, |s| s.1);
        let command = stamped.get(t).copied().or_else(|| {
            let lo = r.setpoints.partition_point(|s| s.0 < *log);
            let hi = r.setpoints.partition_point(|s| s.0 < next_log);
            r.setpoints[lo..hi]
                .iter()
                .rev()
                .find(|s| s.1.stamp.is_none())
                .map(|s| s.1.values.as_slice())
        });
        let twist = at_or_before(&r.twists, *t, WITHIN_NS);
        let imu = at_or_before(&r.imus, *t, WITHIN_NS);
        let (Some(command), Some(twist), Some(imu)) = (command, twist, imu) else {
            missing += 1;
            continue;
        };
        // A step without DVL velocity (lost bottom lock) was not decided on.
        let Ok(m) = motion_of_messages(&mut dvl, twist, imu) else {
            missing += 1;
            continue;
        };
        let guidance = Guidance {
            waypoint: target.waypoint(),
            ..Guidance::default()
        };
        if encoder
            .encode(ranges, &m, guidance, &mut sensor, &mut motion)
            .is_err()
        {
            unencodable += 1;
            continue;
        }
        normalize_observation(&model.normalization, &mut sensor, &mut motion);
        let action = action_for(&model.action, command).ok_or(OfflineError::SingularMapping)?;
        let mut observation = sensor.clone();
        observation.extend_from_slice(&motion);
        r.steps.push((
            *t,
            PolicyStep {
                header: Header::new(Time::from_nanos(*t), ""),
                observation,
                action,
                log_prob: 0.0,
                value: 0.0,
                model_id: REBUILT.into(),
            },
        ));
    }
    counted(
        &mut r.problems,
        missing,
        "scans without a twist, IMU message or command to pair with; left out",
    );
    counted(
        &mut r.problems,
        unencodable,
        "scans or motions could not be encoded (beam count, NaN); left out",
    );
    Ok(())
}

/// Reports `count` inputs that `what` happened to, when there were any.
fn counted(problems: &mut Vec<String>, count: usize, what: &str) {
    if count > 0 {
        problems.push(format!("{count} {what}"));
    }
}

/// The model id of decisions rebuilt from raw topics.
pub const REBUILT: &str = "rebuilt from sensors and commands";

/// One episode being summed up.
struct Open {
    started_in_bag: bool,
    steps: u32,
    return_: f64,
    waypoints: u32,
}

impl Open {
    fn new(started_in_bag: bool) -> Open {
        Open {
            started_in_bag,
            steps: 0,
            return_: 0.0,
            waypoints: 0,
        }
    }

    fn close(self, bag: &str, ending: Option<Ending>) -> BagEpisode {
        BagEpisode {
            bag: bag.to_owned(),
            ending,
            started_in_bag: self.started_in_bag,
            steps: self.steps,
            return_: self.return_,
            waypoints_reached: self.waypoints,
        }
    }
}

impl OfflineData {
    /// Reads the policy/step decisions of the bags in order; each must fit `shapes`.
    pub fn read(bags: &[PathBuf], shapes: Shapes) -> Result<OfflineData, OfflineError> {
        Self::read_inner(bags, shapes, None)
    }

    /// As [`OfflineData::read`] for `model`; a bag without policy/step has its
    /// decisions rebuilt from its raw inputs and commands (see `rebuild_decisions`),
    /// and so does every bag when `rebuild` is set.
    pub fn read_for(
        bags: &[PathBuf],
        model: &ModelMeta,
        rebuild: bool,
    ) -> Result<OfflineData, OfflineError> {
        let shapes = Shapes {
            sensor: model.sensor_len(),
            motion: model.motion_len(),
            actions: model.actions(),
        };
        Self::read_inner(bags, shapes, Some((model, rebuild)))
    }

    fn read_inner(
        bags: &[PathBuf],
        shapes: Shapes,
        model: Option<(&ModelMeta, bool)>,
    ) -> Result<OfflineData, OfflineError> {
        let mut d = OfflineData {
            sensor_len: shapes.sensor,
            motion_len: shapes.motion,
            actions_len: shapes.actions,
            ..Default::default()
        };
        for path in bags {
            let before = d.rewards.len();
            let mut r = read_bag(path, model.is_some())?;
            if let Some((meta, rebuild)) = model
                && (rebuild || r.steps.is_empty())
            {
                r.steps.clear();
                rebuild_decisions(&mut r, meta)?;
            }
            d.add_bag(path, r)?;
            if d.rewards.len() == before {
                return Err(OfflineError::Empty(path.clone()));
            }
        }
        Ok(d)
    }

    pub fn len(&self) -> usize {
        self.rewards.len()
    }

    /// Appends `other`'s transitions (of the same shapes) after these.
    pub fn append(&mut self, other: OfflineData) {
        debug_assert_eq!(
            (self.sensor_len, self.motion_len, self.actions_len),
            (other.sensor_len, other.motion_len, other.actions_len)
        );
        self.sensor.extend(other.sensor);
        self.motion.extend(other.motion);
        self.actions.extend(other.actions);
        self.log_probs.extend(other.log_probs);
        self.rewards.extend(other.rewards);
        self.terminal.extend(other.terminal);
        self.truncated.extend(other.truncated);
        self.episodes.extend(other.episodes);
        for (id, n) in other.model_ids {
            *self.model_ids.entry(id).or_default() += n;
        }
        self.problems.extend(other.problems);
    }

    pub fn is_empty(&self) -> bool {
        self.rewards.is_empty()
    }

    fn add_bag(&mut self, path: &Path, mut r: Recorded) -> Result<(), OfflineError> {
        let bag = path.display().to_string();
        let mut problems = std::mem::take(&mut r.problems);
        let (b, m, a) = (self.sensor_len, self.motion_len, self.actions_len);
        // The first episode starts in the bag if its RESET is there, or if the first
        // decision is at simulation time 0 (a recorder that discovered the event topic
        // after the first RESET went out).
        let first_stamp = r.steps.first().map_or(i64::MAX, |s| s.0);
        let mut open = Open::new(
            first_stamp == 0
                || r.events
                    .iter()
                    .any(|(t, e)| *t <= first_stamp && e.kind == EpisodeEvent::RESET),
        );
        // An episode ended and its RESET has not come yet: girona_sim holds the final
        // state for one step, and the decision made on it belongs to no episode.
        let mut between = false;
        let (mut unpaired, mut non_finite) = (0usize, 0usize);
        // Cuts the data before a left-out decision.
        let cut = |d: &mut OfflineData| {
            if let (Some(tr), Some(&te)) = (d.truncated.last_mut(), d.terminal.last()) {
                *tr |= !te;
            }
        };
        for k in 0..r.steps.len() {
            let (t, step) = &r.steps[k];
            let next = r.steps.get(k + 1).map(|s| s.0);
            let stamp_s = *t as f64 * 1e-9;
            let shape = |what, found, expected| OfflineError::Shape {
                path: path.to_owned(),
                stamp_s,
                what,
                found,
                expected,
            };
            if step.observation.len() != b + m {
                return Err(shape("an observation", step.observation.len(), b + m));
            }
            if step.action.len() != a {
                return Err(shape("an action", step.action.len(), a));
            }
            let i = r.rewards.partition_point(|w| w.0 <= *t);
            let Some(&(end, reward)) = r.rewards.get(i).filter(|w| next.is_none_or(|n| w.0 <= n))
            else {
                // The last decision's reward is past the end of the recording.
                unpaired += usize::from(next.is_some());
                cut(self);
                continue;
            };
            let lo = r.events.partition_point(|e| e.0 <= *t);
            let hi = r.events.partition_point(|e| e.0 <= end);
            let mut ending = None;
            let mut reset = false;
            let mut reached = 0;
            for (_, e) in &r.events[lo..hi] {
                match e.kind {
                    EpisodeEvent::WAYPOINT_REACHED => reached += 1,
                    EpisodeEvent::COLLISION => ending = Some(Ending::Collision),
                    EpisodeEvent::DONE => ending = ending.or(Some(Ending::Done)),
                    EpisodeEvent::TIMEOUT => ending = ending.or(Some(Ending::Timeout)),
                    EpisodeEvent::RESET => reset = true,
                    _ => {}
                }
            }
            if between && reset && ending.is_none() {
                between = false;
                open = Open::new(true);
                continue;
            }
            let finite = step
                .observation
                .iter()
                .chain(&step.action)
                .chain([&step.log_prob, &reward])
                .all(|v| v.is_finite());
            if !finite {
                non_finite += 1;
                cut(self);
                continue;
            }
            self.sensor.extend_from_slice(&step.observation[..b]);
            self.motion.extend_from_slice(&step.observation[b..]);
            self.actions.extend_from_slice(&step.action);
            self.log_probs.push(step.log_prob);
            self.rewards.push(reward);
            self.terminal
                .push(matches!(ending, Some(Ending::Collision | Ending::Done)));
            // A RESET with no ending (the simulator restarted) also ends the episode.
            self.truncated
                .push(ending == Some(Ending::Timeout) || (reset && ending.is_none()));
            *self.model_ids.entry(step.model_id.clone()).or_default() += 1;
            open.steps += 1;
            open.return_ += f64::from(reward);
            open.waypoints += reached;
            if ending.is_some() || reset {
                between = !reset;
                let done = std::mem::replace(&mut open, Open::new(reset));
                self.episodes.push(done.close(&bag, ending));
            }
        }
        cut(self);
        if open.steps > 0 {
            self.episodes.push(open.close(&bag, None));
        }
        counted(
            &mut problems,
            unpaired,
            "decisions had no reward before the next decision; left out, the data is cut there",
        );
        counted(
            &mut problems,
            non_finite,
            "decisions held NaN or infinite values; left out, the data is cut there",
        );
        self.problems
            .extend(problems.into_iter().map(|p| format!("{bag}: {p}")));
        Ok(())
    }

    /// Success, collisions and return over the episodes that start and end in the bags.
    pub fn summary(&self) -> BagSummary {
        let whole: Vec<&BagEpisode> = self
            .episodes
            .iter()
            .filter(|e| e.started_in_bag && e.ending.is_some())
            .collect();
        let k = whole.len().max(1) as f64;
        let rate = |end: Ending| whole.iter().filter(|e| e.ending == Some(end)).count() as f64 / k;
        BagSummary {
            transitions: self.len(),
            episodes: whole.len(),
            success_rate: rate(Ending::Done),
            collision_rate: rate(Ending::Collision),
            timeout_rate: rate(Ending::Timeout),
            mean_return: whole.iter().map(|e| e.return_).sum::<f64>() / k,
            mean_waypoints: whole
                .iter()
                .map(|e| f64::from(e.waypoints_reached))
                .sum::<f64>()
                / k,
        }
    }

    /// Where the data is cut, for whatever reason: no return flows across.
    pub fn ended(&self) -> Vec<bool> {
        self.terminal
            .iter()
            .zip(&self.truncated)
            .map(|(a, b)| *a || *b)
            .collect()
    }

    /// Every decision of the model that already ran on the vehicle: deterministic mode
    /// records a log-probability of exactly 0.
    pub fn deterministic(&self) -> bool {
        self.log_probs.iter().all(|&l| l == 0.0)
    }

    /// Mean |recorded log-prob - log-prob under `policy`| of the recorded actions:
    /// about 0 when `policy` is the one that recorded them.
    pub fn log_prob_gap(&self, policy: &impl Policy) -> f64 {
        let (mean, _) = policy.evaluate(&self.sensor, &self.motion);
        let log_std = policy.log_std();
        let a = self.actions_len;
        let sum: f64 = (0..self.len())
            .map(|i| {
                let row = i * a..(i + 1) * a;
                let lp = gaussian_log_prob(&self.actions[row.clone()], &mean[row], &log_std);
                f64::from((lp - self.log_probs[i]).abs())
            })
            .sum();
        sum / self.len().max(1) as f64
    }

    /// The data as a rollout valued by `policy` now, with `rewards` (scaled as the
    /// trainer scales them): a cut bootstraps from the value of its own observation
    /// (the next one was not recorded), a terminal step from 0.
    pub fn rollout(&self, policy: &impl Policy, rewards: &[f32]) -> Rollout {
        let (_, values) = policy.evaluate(&self.sensor, &self.motion);
        let n = self.len();
        let next_values = (0..n)
            .map(|i| {
                if self.terminal[i] {
                    0.0
                } else if self.truncated[i] {
                    values[i]
                } else {
                    values[i + 1]
                }
            })
            .collect();
        Rollout {
            envs: 1,
            steps: n,
            sensor_len: self.sensor_len,
            motion_len: self.motion_len,
            actions_len: self.actions_len,
            sensor: self.sensor.clone(),
            motion: self.motion.clone(),
            actions: self.actions.clone(),
            log_probs: self.log_probs.clone(),
            values,
            rewards: rewards.to_vec(),
            ended: (0..n)
                .map(|i| self.terminal[i] || self.truncated[i])
                .collect(),
            next_values,
            starts: (0..n)
                .map(|i| i == 0 || self.terminal[i - 1] || self.truncated[i - 1])
                .collect(),
            states: Vec::new(),
            sequence: n.max(1),
            episodes: Vec::new(),
            mean_reward: self.rewards.iter().map(|&r| f64::from(r)).sum::<f64>() / n.max(1) as f64,
        }
    }
}
