//! The node: DDS around [`PolicyCore`], which decides everything (one decision per
//! new primary observation, the watchdog, the fail-safe; docs/architecture.md's
//! policy table). This file reads parameters, subscribes, feeds the core every
//! message with its arrival time, waits for what the core waits for, and publishes
//! and logs what it returns.

use crate::model_feed::ModelFeed;
use crate::reload::Reloader;
use anyhow::{Context, Result, bail};
use auv_msgs::auv::{EpisodeEvent, PolicyStep};
use auv_msgs::cola2_msgs::{self, NavSts};
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::sensor_msgs::Imu;
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_policy::core::{Input, Output, PolicyCore, Settings, Topics};
use auv_policy::safety::SafetySettings;
use auv_policy::velocity_request::{self, VelocitySettings};
use auv_policy::{Mode, Model, Runner, Sampler, Task};
use auv_runtime::feed::{BadInput, BeaconSubs, FrameSub, drain_into, recv_into};
use auv_runtime::{NodeClock, NodeConfig, ParamSpec, Publisher, RosNode, Subscriber, Switch, qos};
use std::path::PathBuf;
use std::time::{Duration, Instant};
fn params() -> Vec<ParamSpec> {
    let d = Settings::default();
    let v = VelocitySettings::default();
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
            d.input_timeout.as_secs_f64(),
            "an input older than this (wall clock) means zero thrust, s",
        )
        .range(0.01, 3600.0),
        ParamSpec::double(
            "beacon_timeout_s",
            d.beacon_timeout.as_secs_f64(),
            "beacon models: no fix on beacon/relative for this long (wall clock) means zero \
             thrust; single lost fixes are normal and only age the one in use, s",
        )
        .range(0.01, 3600.0),
        ParamSpec::double(
            "sync_wait_s",
            d.sync_wait.as_secs_f64(),
            "how long a decision waits for the twist and IMU stamped like its observation \
             (and, for beacon models, for beacon/progress to reach that stamp) before using \
             older ones (wall clock); lockstep runs can wait as long as the simulator does \
             (its lockstep_timeout_s), so a late message never changes the run, s",
        )
        .range(0.0, 3600.0),
        ParamSpec::double(
            "rate_hz",
            1.0 / d.period.as_secs_f64(),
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
            "model_topic",
            "",
            "a distributed learner's models (auv_msgs/ModelChunk, e.g. /train/model): \
             each new version is checked, written over `model` and reloaded; empty: off",
        ),
        ParamSpec::string(
            "robot_name",
            "girona500",
            "frame prefix of published headers",
        ),
        ParamSpec::string(
            "interface",
            "native",
            "navigation in: native (dvl/twist + imu/data) or cola2 (COLA2's \
             navigator/navigation, cola2_msgs/NavSts)",
        ),
        ParamSpec::double(
            "max_depth_m",
            0.0,
            "safety envelope: zero thrust deeper than this (interface:=cola2, from NavSts); \
             0: off, m",
        )
        .range(0.0, 12000.0),
        ParamSpec::double(
            "min_altitude_m",
            0.0,
            "safety envelope: zero thrust nearer the seabed than this while the altitude \
             is known (interface:=cola2); 0: off, m",
        )
        .range(0.0, 1000.0),
        ParamSpec::double(
            "max_slew_per_s",
            0.0,
            "safety: fastest a setpoint may change, full-scale units per second by the \
             observations' stamps (fail-safe zeros are immediate); 0: off",
        )
        .range(0.0, 1000.0),
        ParamSpec::string(
            "output",
            "thrusters",
            "commands out: thrusters (thrusters/setpoints, Float64MultiArray), \
             cola2_setpoints (COLA2's controller/thruster_setpoints, cola2_msgs/Setpoints) \
             or body_velocity_req (COLA2's controller/body_velocity_req, \
             cola2_msgs/BodyVelocityReq: surge and yaw rate for COLA2's controller to fly)",
        ),
        ParamSpec::double(
            "full_surge_m_s",
            v.full_surge_m_s,
            "output:=body_velocity_req: surge requested at full surge command (the \
             vehicle's steady speed at full thrust), m/s",
        )
        .range(0.01, 10.0),
        ParamSpec::double(
            "full_yaw_rate_rad_s",
            v.full_yaw_rate_rad_s,
            "output:=body_velocity_req: turn rate requested at full yaw command, rad/s",
        )
        .range(0.01, 10.0),
        ParamSpec::string(
            "requester",
            &v.requester,
            "output:=body_velocity_req: the requests' GoalDescriptor requester",
        ),
        ParamSpec::integer(
            "priority",
            i64::from(v.priority),
            "output:=body_velocity_req: the requests' GoalDescriptor priority (COLA2's \
             PRIORITY_NORMAL is 10; of two live requests the higher wins)",
        )
        .range(0.0, 100.0),
    ]
}

pub fn print_help() {
    println!(
        "policy_node: ONNX PPO policy for the Girona 500.\n\n\
         usage: policy_node --ros-args -p model:=FILE.onnx [-p name:=value ...]\n\
         \x20      policy_node check MODEL.onnx...   (the contract check, no DDS)\n\
         \x20      policy_node decide --model M.onnx IMAGE|DIR|BAG... (--help: its options)\n\n\
         topics (in the node namespace, default /girona500):\n\
         \x20 in:  dvl/twist and imu/data (interface:=cola2: navigator/navigation),\n\
         \x20      episode/events, and sonar/scan (obstacle models) or camera/image_raw\n\
         \x20      (pipeline models); beacon/relative and beacon/progress (beacon models)\n\
         \x20 out: thrusters/setpoints (output:=cola2_setpoints:\n\
         \x20      controller/thruster_setpoints; output:=body_velocity_req:\n\
         \x20      controller/body_velocity_req), stamped with the observation; policy/step\n\
         services: ~/disable_thrusters (std_srvs/Trigger): zero thrust from the next\n\
         \x20      decision until ~/enable_thrusters\n\n\
         parameters:"
    );
    print!("{}", auv_runtime::params::help_table(&params()));
}

/// A parameter whose 0 means off.
fn positive(v: f64) -> Option<f64> {
    (v > 0.0).then_some(v)
}

/// Undecodable messages go to the core's rate-limited warning.
const BAD: BadInput<PolicyCore> = PolicyCore::on_bad_input;

/// Where the vehicle's motion comes from (`interface`; subscribers are large, so
/// boxed).
enum Navigation {
    Native {
        twist: Box<Subscriber<TwistStamped>>,
        imu: Box<Subscriber<Imu>>,
    },
    Cola2(Box<Subscriber<NavSts>>),
}

impl Navigation {
    fn topics(&self) -> (String, String) {
        match self {
            Navigation::Native { twist, imu } => (twist.topic().to_owned(), imu.topic().to_owned()),
            Navigation::Cola2(nav) => (nav.topic().to_owned(), nav.topic().to_owned()),
        }
    }
}

/// Where the commands go (`output`).
enum Commands {
    Thrusters(Publisher<Float64MultiArray>),
    /// With the node's clock, which stamps the fail-safe zeros that answer no
    /// observation.
    Cola2(Publisher<cola2_msgs::Setpoints>, NodeClock),
    Velocity(
        Publisher<cola2_msgs::BodyVelocityReq>,
        NodeClock,
        VelocitySettings,
    ),
}

impl Commands {
    fn publish(&self, s: &Setpoints, frame: &str) -> Result<()> {
        match self {
            Commands::Thrusters(p) => p.publish(s.to_msg())?,
            Commands::Cola2(p, clock) => p.publish(s.to_cola2(frame, clock.now()))?,
            Commands::Velocity(p, clock, v) => {
                p.publish(velocity_request::request(v, s, frame, clock.now()))?
            }
        }
        Ok(())
    }

    fn topic(&self) -> &str {
        match self {
            Commands::Thrusters(p) => p.topic(),
            Commands::Cola2(p, _) => p.topic(),
            Commands::Velocity(p, ..) => p.topic(),
        }
    }
}

struct Shell {
    core: PolicyCore,
    primary: FrameSub,
    navigation: Navigation,
    events: Subscriber<EpisodeEvent>,
    beacon: Option<BeaconSubs>,
    commands: Commands,
    frame: String,
    steps: Publisher<PolicyStep>,
    reloader: Reloader,
    model_feed: Option<ModelFeed>,
    /// ~/enable_thrusters and ~/disable_thrusters: the safety layer's switch.
    thrusters: Switch,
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
    let primary = FrameSub::new(&mut node, task == Task::Pipeline)?;
    let navigation = match node.param_string("interface")?.as_str() {
        "native" => Navigation::Native {
            twist: Box::new(node.subscriber("dvl/twist", qos::reliable(10))?),
            imu: Box::new(node.subscriber("imu/data", qos::reliable(10))?),
        },
        "cola2" => Navigation::Cola2(Box::new(
            node.subscriber("navigator/navigation", qos::reliable(10))?,
        )),
        other => bail!("parameter `interface` = {other:?}: expected native or cola2"),
    };
    let commands = match node.param_string("output")?.as_str() {
        "thrusters" => {
            Commands::Thrusters(node.publisher("thrusters/setpoints", qos::reliable(10))?)
        }
        "cola2_setpoints" => Commands::Cola2(
            node.publisher("controller/thruster_setpoints", qos::reliable(10))?,
            node.clock().clone(),
        ),
        "body_velocity_req" => {
            velocity_request::check_mapping(&model.meta().action)
                .map_err(|e| anyhow::anyhow!("parameter `output`: {e}"))?;
            let settings = VelocitySettings {
                full_surge_m_s: node.param_f64("full_surge_m_s")?,
                full_yaw_rate_rad_s: node.param_f64("full_yaw_rate_rad_s")?,
                requester: node.param_string("requester")?,
                priority: node.param_i64("priority")? as u32,
            };
            Commands::Velocity(
                node.publisher("controller/body_velocity_req", qos::reliable(10))?,
                node.clock().clone(),
                settings,
            )
        }
        other => bail!(
            "parameter `output` = {other:?}: expected thrusters, cola2_setpoints or \
             body_velocity_req"
        ),
    };
    let settings = Settings {
        input_timeout: Duration::from_secs_f64(node.param_f64("input_timeout_s")?),
        beacon_timeout: Duration::from_secs_f64(node.param_f64("beacon_timeout_s")?),
        sync_wait: Duration::from_secs_f64(node.param_f64("sync_wait_s")?),
        period: Duration::from_secs_f64(1.0 / node.param_f64("rate_hz")?),
        frame: format!("{}/base_link", node.param_string("robot_name")?),
        safety: SafetySettings {
            max_depth_m: positive(node.param_f64("max_depth_m")?),
            min_altitude_m: positive(node.param_f64("min_altitude_m")?),
            max_slew_per_s: positive(node.param_f64("max_slew_per_s")?),
        },
    };
    if settings.safety.needs_depth() && matches!(navigation, Navigation::Native { .. }) {
        bail!(
            "parameters `max_depth_m` and `min_altitude_m` need the depth and altitude of \
             COLA2's navigation: set interface:=cola2, or leave them at 0 (off)"
        );
    }
    let frame = settings.frame.clone();
    let (twist, imu) = navigation.topics();
    let topics = Topics {
        primary: primary.topic().to_owned(),
        twist,
        imu,
        beacon: node.resolve_topic("beacon/relative")?,
    };
    let core = PolicyCore::new(
        Runner::new(model, sampler),
        settings,
        topics,
        Instant::now(),
    );
    let beacon = BeaconSubs::new(&mut node, core.wants_beacon())?;
    let model_topic = node.param_string("model_topic")?;
    let mut shell = Shell {
        core,
        primary,
        navigation,
        events: node.subscriber("episode/events", qos::reliable(100))?,
        beacon,
        commands,
        frame,
        // Deeper than the control topics: only recorders read it, and a recorder
        // that stalls (a chunk written, a busy core) must not lose training data.
        steps: node.publisher("policy/step", qos::reliable(qos::RECORDED_DEPTH))?,
        model_feed: ModelFeed::new(&mut node, &model_topic, path.clone())?,
        reloader: Reloader::new(
            path,
            Duration::from_secs_f64(node.param_f64("reload_check_s")?),
        ),
        thrusters: Switch::new(&mut node, "~/enable_thrusters", "~/disable_thrusters")?,
    };
    let (twist, imu) = shell.navigation.topics();
    let navigation = match twist == imu {
        true => twist,
        false => format!("{twist} + {imu}"),
    };
    log::info!(
        "{} + {navigation} -> {}, {}",
        shell.primary.topic(),
        shell.commands.topic(),
        shell.steps.topic()
    );
    let result = node.run_until_stopped(shell.run());
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}

impl Shell {
    async fn run(&mut self) -> Result<()> {
        loop {
            self.poll_reload();
            let left = self
                .core
                .next_deadline()
                .saturating_duration_since(Instant::now());
            match self.core.awaited() {
                Some(input) => self.wait_for(input, left).await,
                None => match self.primary.next(left).await {
                    Ok(Some(observation)) => {
                        let now = Instant::now();
                        self.feed();
                        self.core.on_observation(observation, now);
                    }
                    Ok(None) => self.feed(),
                    Err(e) => self.core.on_bad_input(&e, Instant::now()),
                },
            }
            self.feed();
            self.thrusters
                .serve(|enable| self.core.on_thrusters_enabled(enable))?;
            for output in self.core.poll(Instant::now()) {
                match output {
                    Output::Setpoints(s) => self.commands.publish(&s, &self.frame)?,
                    Output::Step(s) => self.steps.publish(s)?,
                    Output::Log(level, line) => log::log!(level, "{line}"),
                }
            }
        }
    }

    /// Waits up to `left` for the next message of `input`.
    async fn wait_for(&mut self, input: Input, left: Duration) {
        let core = &mut self.core;
        match (input, &self.beacon, &self.navigation) {
            (Input::Twist | Input::Imu, _, Navigation::Cola2(nav)) => {
                recv_into(nav, left, core, |c, m, t| c.on_navigation(&m, t), BAD).await
            }
            (Input::Twist, _, Navigation::Native { twist, .. }) => {
                recv_into(twist, left, core, PolicyCore::on_twist, BAD).await
            }
            (Input::Imu, _, Navigation::Native { imu, .. }) => {
                recv_into(imu, left, core, PolicyCore::on_imu, BAD).await
            }
            (Input::BeaconProgress, Some(b), _) => {
                let feed = PolicyCore::on_beacon_progress;
                recv_into(&b.progress, left, core, feed, BAD).await
            }
            (Input::BeaconProgress, None, _) => {}
        }
    }

    /// Gives the core every message waiting on the secondary topics.
    fn feed(&mut self) {
        let core = &mut self.core;
        drain_into(&self.events, core, |c, m, _| c.on_event(m), BAD);
        match &self.navigation {
            Navigation::Native { twist, imu } => {
                drain_into(twist, core, PolicyCore::on_twist, BAD);
                drain_into(imu, core, PolicyCore::on_imu, BAD);
            }
            Navigation::Cola2(nav) => drain_into(nav, core, |c, m, t| c.on_navigation(&m, t), BAD),
        }
        if let Some(b) = &self.beacon {
            drain_into(&b.fixes, core, |c, m, _| c.on_beacon_fix(m), BAD);
            drain_into(&b.progress, core, PolicyCore::on_beacon_progress, BAD);
        }
    }

    fn poll_reload(&mut self) {
        if let Some(feed) = &mut self.model_feed {
            feed.poll();
        }
        match self.reloader.poll() {
            None => {}
            Some(Ok(model)) => self.core.swap_model(model),
            Some(Err(e)) => self.core.reload_failed(&e),
        }
    }
}
