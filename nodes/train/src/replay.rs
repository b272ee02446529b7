//! A recorded bag's inputs through policy_node's and reward_node's cores in-process,
//! with no DDS: what `launch_scripts/replay.sh` does with bag_play and the two nodes,
//! at the speed of the computation. Each input is fed at the instant the recorder
//! received it (its log time), the cores are polled at every deadline in between, and
//! what they publish is written to a bag with the topics and types replay.sh records
//! (the bag's own episode events among them, as bag_play republishes them there), so
//! the same reports read it.

use auv_bag::{BagError, BagReader, BagWriter, TopicId, TopicSpec, WriterOptions};
use auv_msgs::auv::{CenterLine, EpisodeEvent, PolicyStep, Reward};
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::sensor_frame::SensorFrame;
use auv_msgs::sensor_msgs::{Image, Imu, LaserScan};
use auv_msgs::std_msgs::Float64MultiArray;
use auv_msgs::{CdrError, RosMessage, cdr};
use auv_policy::core::{self as policy, PolicyCore};
use auv_policy::{Model, ModelError, Runner, Sampler, Task};
use auv_reward::core::{self as reward, RewardCore};
use auv_reward::{ConfigError, RewardConfig};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use thiserror::Error;

/// The graph's namespace, as the launch scripts run it.
const NS: &str = "/girona500";

/// Why a replay stopped; the cause, where there is one, is the error's source (the
/// binary prints it as "Caused by").
#[derive(Debug, Error)]
pub enum ReplayError {
    #[error("bag {path}")]
    Bag {
        path: PathBuf,
        #[source]
        source: BagError,
    },
    #[error("{location}: {topic} does not decode")]
    Decode {
        location: String,
        topic: String,
        #[source]
        source: CdrError,
    },
    #[error("model {path}")]
    Model {
        path: PathBuf,
        #[source]
        source: Box<ModelError>,
    },
    #[error("reward settings")]
    Reward(#[from] ConfigError),
    #[error(
        "{0} has neither {NS}/sonar/scan nor {NS}/camera/image_raw to replay (a bag of the graph: bag_record -a, or obstacle_avoidance.sh --record)"
    )]
    NoSensor(PathBuf),
    #[error("{bag} holds {sensor}, but model {model} is for the {task} task")]
    WrongTask {
        bag: PathBuf,
        sensor: String,
        model: PathBuf,
        task: &'static str,
    },
}

/// How the nodes are set up, as their parameters would set them.
#[derive(Debug, Clone)]
pub struct ReplaySettings {
    pub model: PathBuf,
    pub mode: auv_policy::Mode,
    pub seed: u64,
    pub policy: policy::Settings,
    pub reward: reward::Settings,
    pub reward_config: RewardConfig,
}

/// What a replay did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayReport {
    /// Input messages fed (sensor frames, twists, IMU, events).
    pub inputs: u64,
    /// Decisions (policy/step) and rewards published.
    pub decisions: u64,
    pub rewards: u64,
    /// Wall time of the replay (reading the bag, deciding, rewarding, writing),
    /// without loading the model: what a running node graph spends on the bag.
    pub wall: Duration,
    /// Wall time of loading and optimising the model (a node's start-up).
    pub model_load: Duration,
}

/// An input the nodes read, decoded.
enum Input {
    Frame(SensorFrame),
    Twist(TwistStamped),
    Imu(Box<Imu>),
    Event(EpisodeEvent),
}

/// The bag's inputs in the order the recorder received them, with their log times.
fn inputs(path: &Path) -> Result<Vec<(u64, Input)>, ReplayError> {
    let bag_error = |source| ReplayError::Bag {
        path: path.to_owned(),
        source,
    };
    let reader = BagReader::open(path).map_err(bag_error)?;
    let mut out = Vec::new();
    let mut failed = None;
    reader
        .read(|m| {
            let Some(topic) = m.topic().strip_prefix(NS) else {
                return ControlFlow::Continue(());
            };
            let input = match topic {
                "/sonar/scan" => {
                    cdr::decode::<LaserScan>(m.data).map(|s| Input::Frame(SensorFrame::Scan(s)))
                }
                "/camera/image_raw" => {
                    cdr::decode::<Image>(m.data).map(|i| Input::Frame(SensorFrame::Image(i)))
                }
                "/dvl/twist" => cdr::decode(m.data).map(Input::Twist),
                "/imu/data" => cdr::decode(m.data).map(|i| Input::Imu(Box::new(i))),
                "/episode/events" => cdr::decode(m.data).map(Input::Event),
                _ => return ControlFlow::Continue(()),
            };
            match input {
                Ok(i) => {
                    out.push((m.log_time_ns, i));
                    ControlFlow::Continue(())
                }
                Err(source) => {
                    failed = Some(ReplayError::Decode {
                        location: m.location(),
                        topic: m.topic().to_owned(),
                        source,
                    });
                    ControlFlow::Break(())
                }
            }
        })
        .map_err(bag_error)?;
    if let Some(e) = failed {
        return Err(e);
    }
    out.sort_by_key(|(t, _)| *t);
    Ok(out)
}

/// The output bag: one topic per output of the two nodes.
struct Outputs {
    writer: BagWriter,
    topics: BTreeMap<&'static str, TopicId>,
    path: PathBuf,
}

impl Outputs {
    fn create(path: &Path) -> Result<Outputs, ReplayError> {
        let bag_error = |source| ReplayError::Bag {
            path: path.to_owned(),
            source,
        };
        let mut writer = BagWriter::create(path, WriterOptions::default()).map_err(bag_error)?;
        let mut topics = BTreeMap::new();
        for (name, type_name) in [
            ("reward", Reward::TYPE_NAME),
            ("policy/step", PolicyStep::TYPE_NAME),
            ("thrusters/setpoints", Float64MultiArray::TYPE_NAME),
            ("hough/center_line", CenterLine::TYPE_NAME),
            ("episode/events", EpisodeEvent::TYPE_NAME),
        ] {
            let id = writer
                .add_topic(TopicSpec::known(&format!("{NS}/{name}"), type_name))
                .map_err(bag_error)?;
            topics.insert(name, id);
        }
        Ok(Outputs {
            writer,
            topics,
            path: path.to_owned(),
        })
    }

    fn write<M: RosMessage>(&mut self, topic: &str, at_ns: u64, m: &M) -> Result<(), ReplayError> {
        let data = cdr::encode(m).map_err(|source| ReplayError::Decode {
            location: self.path.display().to_string(),
            topic: topic.to_owned(),
            source,
        })?;
        self.writer
            .write(self.topics[topic], at_ns, at_ns, &data)
            .map_err(|source| ReplayError::Bag {
                path: self.path.clone(),
                source,
            })
    }
}

/// The two cores and where their outputs go.
struct Graph {
    policy: PolicyCore,
    reward: RewardCore,
    out: Outputs,
    report: ReplayReport,
    /// The instant of log time 0.
    t0: Instant,
    first_ns: u64,
}

impl Graph {
    fn at(&self, instant: Instant) -> u64 {
        self.first_ns + instant.saturating_duration_since(self.t0).as_nanos() as u64
    }

    /// Polls both cores at every deadline up to `now`, then at `now`.
    fn advance(&mut self, now: Instant) -> Result<(), ReplayError> {
        loop {
            let policy_due = Some(self.policy.next_deadline()).filter(|d| *d < now);
            let reward_due = self.reward.next_deadline().filter(|d| *d < now);
            let due = match (policy_due, reward_due) {
                (Some(p), Some(r)) => p.min(r),
                (Some(d), None) | (None, Some(d)) => d,
                (None, None) => break,
            };
            self.poll(due)?;
        }
        self.poll(now)
    }

    fn poll(&mut self, now: Instant) -> Result<(), ReplayError> {
        let at = self.at(now);
        for o in self.policy.poll(now) {
            match o {
                policy::Output::Setpoints(s) => {
                    self.out.write("thrusters/setpoints", at, &s.to_msg())?
                }
                policy::Output::Step(s) => {
                    self.report.decisions += 1;
                    self.out.write("policy/step", at, &s)?
                }
                policy::Output::Log(level, line) => log::log!(level, "policy_node: {line}"),
            }
        }
        for o in self.reward.poll(now) {
            match o {
                reward::Output::Reward(r) => {
                    self.report.rewards += 1;
                    self.out.write("reward", at, &r)?
                }
                reward::Output::CenterLine(c) => self.out.write("hough/center_line", at, &c)?,
                reward::Output::DebugImage(_) => {}
                reward::Output::Event(e) => self.out.write("episode/events", at, &e)?,
                reward::Output::Log(level, line) => log::log!(level, "reward_node: {line}"),
            }
        }
        Ok(())
    }
}

/// Replays the inputs of the bag at `bag` through the cores set up by `settings`,
/// writing what they publish to a new bag at `out`.
pub fn replay(
    bag: &Path,
    settings: &ReplaySettings,
    out: &Path,
) -> Result<ReplayReport, ReplayError> {
    let start = Instant::now();
    let inputs = inputs(bag)?;
    let camera = inputs
        .iter()
        .any(|(_, i)| matches!(i, Input::Frame(SensorFrame::Image(_))));
    let scans = inputs
        .iter()
        .any(|(_, i)| matches!(i, Input::Frame(SensorFrame::Scan(_))));
    if !camera && !scans {
        return Err(ReplayError::NoSensor(bag.to_owned()));
    }
    let loading = Instant::now();
    let model = Model::load(&settings.model).map_err(|source| ReplayError::Model {
        path: settings.model.clone(),
        source: Box::new(source),
    })?;
    let model_load = loading.elapsed();
    let task = model.meta().task;
    if camera != (task == Task::Pipeline) {
        return Err(ReplayError::WrongTask {
            bag: bag.to_owned(),
            sensor: if camera {
                "camera frames"
            } else {
                "sonar scans"
            }
            .to_owned(),
            model: settings.model.clone(),
            task: task.name(),
        });
    }
    let t0 = Instant::now();
    let runner = Runner::new(model, Sampler::new(settings.mode, settings.seed));
    let policy = PolicyCore::new(
        runner,
        settings.policy.clone(),
        policy::Topics::relative(task),
        t0,
    );
    let (config, rs, topics) = (
        &settings.reward_config,
        settings.reward.clone(),
        reward::Topics::relative(camera),
    );
    let reward = match camera {
        true => RewardCore::pipeline(config, rs, topics, t0)?,
        false => RewardCore::obstacle(config, rs, topics, t0),
    };
    let mut graph = Graph {
        policy,
        reward,
        out: Outputs::create(out)?,
        report: ReplayReport::default(),
        t0,
        first_ns: inputs.first().map_or(0, |(t, _)| *t),
    };
    for (t, input) in inputs {
        let now = t0 + Duration::from_nanos(t - graph.first_ns);
        graph.advance(now)?;
        graph.report.inputs += 1;
        match input {
            Input::Frame(f) => {
                graph.reward.on_sensor(f.clone(), now);
                graph.policy.on_observation(f, now);
            }
            Input::Twist(m) => {
                graph.reward.on_twist(m.clone(), now);
                graph.policy.on_twist(m, now);
            }
            Input::Imu(m) => graph.policy.on_imu(*m, now),
            Input::Event(e) => {
                // bag_play's copy of the event is on the topic the DDS replay records.
                graph.out.write("episode/events", t, &e)?;
                graph.reward.on_event(e.clone());
                graph.policy.on_event(e);
            }
        }
        graph.poll(now)?;
    }
    // What is still waiting gets its deadline.
    let last = graph
        .policy
        .next_deadline()
        .max(graph.reward.next_deadline().unwrap_or(t0));
    graph.advance(last + Duration::from_nanos(1))?;
    let path = graph.out.path.clone();
    graph
        .out
        .writer
        .finish()
        .map_err(|source| ReplayError::Bag { path, source })?;
    graph.report.model_load = model_load;
    graph.report.wall = start.elapsed() - model_load;
    Ok(graph.report)
}
