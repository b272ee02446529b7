//! What the three sensor nodes share around DDS: `--help`, the parameters that name
//! girona_sim's scenario and seed and the frame prefix, opening the node on them, and
//! following girona_sim's episodes.

use crate::follow::EpisodeTracker;
use anyhow::{Context, Result, bail};
use auv_msgs::auv::EpisodeEvent;
use auv_runtime::{NodeConfig, ParamSpec, RosNode, Subscriber};
use auv_sim::Scenario;
use std::path::PathBuf;

/// How a sensor node presents itself.
pub struct About {
    pub name: &'static str,
    /// One line on what it is.
    pub what: &'static str,
    /// Its outputs, for `--help`.
    pub outputs: &'static str,
    /// The scenario it opens when none is given.
    pub default_scenario: &'static str,
    /// What `robot_name` prefixes, for `--help`.
    pub robot_help: &'static str,
}

/// An open sensor node with the scenario girona_sim runs.
pub struct SensorNode {
    pub node: RosNode,
    pub scenario_path: PathBuf,
    pub scenario: Scenario,
    /// girona_sim's seed: episode k is seeded seed + k.
    pub seed: u64,
    pub robot: String,
}

/// The parameters every sensor node takes, then `extra`.
fn params(about: &About, extra: &[ParamSpec]) -> Vec<ParamSpec> {
    let mut p = vec![
        ParamSpec::string(
            "scenario",
            about.default_scenario,
            "scenario file: the same one girona_sim runs",
        ),
        ParamSpec::integer(
            "seed",
            0,
            "girona_sim's seed (episode k is seeded seed + k)",
        )
        .range(0.0, 9.0e15),
        ParamSpec::string("robot_name", "girona500", about.robot_help),
    ];
    p.extend_from_slice(extra);
    p
}

/// Opens the node (namespace /girona500) with its parameters and loads the scenario;
/// `None` when `--help` was asked for and printed.
pub fn open(about: &About, extra: &[ParamSpec]) -> Result<Option<SensorNode>> {
    let name = about.name;
    if auv_runtime::args::help_requested() {
        print!(
            "{name}: {}\n\nusage: {name} [--ros-args -p name:=value ...]\n\n\
             topics (in the node namespace, default /girona500):\n\
             \x20 in: ground_truth/odometry, episode/events\n\x20 out: {}\n\nparameters:\n{}",
            about.what,
            about.outputs,
            auv_runtime::params::help_table(&params(about, extra))
        );
        return Ok(None);
    }
    let node = RosNode::from_env(NodeConfig {
        name,
        namespace: "/girona500",
        params: params(about, extra),
    })?;
    if let Some(arg) = node.user_args().first() {
        bail!("unexpected argument {arg:?}: {name} takes ROS parameters (-p name:=value)");
    }
    let scenario_path = PathBuf::from(node.param_string("scenario")?);
    let scenario = Scenario::load(&scenario_path).context("parameter `scenario`")?;
    let seed = node.param_i64("seed")? as u64;
    let robot = node.param_string("robot_name")?;
    Ok(Some(SensorNode {
        node,
        scenario_path,
        scenario,
        seed,
        robot,
    }))
}

/// Follows every waiting episode event; returns the seed of the last episode that
/// started, if one did (the sensor then draws that episode's noise or look).
pub fn follow_events(
    tracker: &mut EpisodeTracker,
    events: &Subscriber<EpisodeEvent>,
) -> Result<Option<u64>> {
    let mut started = None;
    while let Some(e) = events.try_recv()? {
        if tracker.on_event(&e)? {
            started = Some(tracker.episode_seed(e.episode_id));
        }
    }
    Ok(started)
}

/// The vehicle file's `sensors.<key>` entry through `parse`, or the defaults with a
/// warning when the vehicle has none.
pub fn sensor_config<T: Default, E: std::error::Error + Send + Sync + 'static>(
    scenario: &Scenario,
    key: &str,
    parse: impl Fn(&serde_yaml_ng::Value) -> Result<T, E>,
) -> Result<T> {
    match scenario.vehicle.sensors.get(key) {
        Some(v) => parse(v).with_context(|| format!("vehicle file, sensors.{key}")),
        None => {
            log::warn!(
                "vehicle `{}` has no sensors.{key}: using the defaults",
                scenario.vehicle.name
            );
            Ok(T::default())
        }
    }
}
