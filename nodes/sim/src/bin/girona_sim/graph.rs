//! girona_sim as a ROS 2 node: thrusters/setpoints (or a body wrench) in; /clock,
//! ground truth, DVL, IMU, episode events and /tf out; `~/reset` to start a new
//! episode. Modes: real time (scaled), as fast as possible, and lockstep with the
//! policy (one control period per setpoints message stamped with the current time).

use anyhow::{Context, Result, bail};
use auv_msgs::geometry_msgs::WrenchStamped;
use auv_msgs::setpoints::Setpoints;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_msgs::std_srvs::{Trigger, TriggerResponse};
use auv_runtime::{NodeConfig, ParamSpec, Publisher, RosNode, Subscriber, qos};
use auv_sim::episode::{Event, EventKind};
use auv_sim::ros::{self, Frames};
use auv_sim::{Command, Scenario, Simulator};
use nalgebra::Vector6;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const MODES: &str = "realtime, fast or lockstep";

fn params() -> Vec<ParamSpec> {
    vec![
        ParamSpec::string(
            "scenario",
            &super::default_scenario("maze_simple.yaml"),
            "scenario file (world, vehicle, start, episode limits)",
        ),
        ParamSpec::integer("seed", 0, "episode k is seeded with seed + k").range(0.0, 9.0e15),
        ParamSpec::string("mode", "realtime", "realtime, fast or lockstep"),
        ParamSpec::double("rate_factor", 1.0, "realtime: sim seconds per wall second")
            .range(0.01, 1000.0),
        ParamSpec::double(
            "setpoint_timeout_s",
            0.2,
            "realtime/fast: commands older than this (sim time) mean zero thrust [s]",
        )
        .range(0.0, 3600.0),
        ParamSpec::double(
            "lockstep_timeout_s",
            2.0,
            "lockstep: wall time to wait for stamped setpoints before warning and \
             re-publishing the state [s]",
        )
        .range(0.01, 3600.0),
        ParamSpec::bool("auto_reset", true, "start a new episode when one ends"),
        ParamSpec::integer(
            "max_episodes",
            0,
            "stop after this many episodes end (0: never)",
        )
        .range(0.0, 1e9),
        ParamSpec::string(
            "command_input",
            "setpoints",
            "setpoints (thrusters/setpoints, Float64MultiArray) or wrench \
             (thrusters/wrench, WrenchStamped in base_link, bypassing allocation)",
        ),
        ParamSpec::string("robot_name", "girona500", "frame prefix: <robot>/base_link"),
    ]
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Realtime,
    Fast,
    Lockstep,
}

/// A command as received: stamp (ns, if it had one) and what to apply.
#[derive(Debug, Clone)]
struct Received {
    stamp_ns: Option<u64>,
    setpoints: Vec<f64>,
    wrench: Option<Vector6<f64>>,
    /// Sim time when it arrived, ns.
    at_ns: u64,
}

impl Received {
    fn command(&self) -> Command<'_> {
        match self.wrench {
            Some(w) => Command::Wrench(w),
            None => Command::Setpoints(&self.setpoints),
        }
    }
}

enum Input {
    Setpoints(Subscriber<Float64MultiArray>),
    Wrench(Subscriber<WrenchStamped>),
}

impl Input {
    fn decode_setpoints(msg: Float64MultiArray, at_ns: u64) -> Received {
        let s = Setpoints::from_msg(&msg);
        Received {
            stamp_ns: s.stamp.map(|t| t.to_nanos().max(0) as u64),
            setpoints: s.values,
            wrench: None,
            at_ns,
        }
    }

    fn decode_wrench(msg: WrenchStamped, at_ns: u64) -> Received {
        let ns = msg.header.stamp.to_nanos();
        Received {
            stamp_ns: (ns > 0).then_some(ns as u64),
            setpoints: Vec::new(),
            wrench: Some(ros::wrench_frd(&msg)),
            at_ns,
        }
    }

    fn try_recv(&self, at_ns: u64) -> Result<Option<Received>> {
        Ok(match self {
            Input::Setpoints(s) => s.try_recv()?.map(|m| Self::decode_setpoints(m, at_ns)),
            Input::Wrench(s) => s.try_recv()?.map(|m| Self::decode_wrench(m, at_ns)),
        })
    }

    async fn recv_timeout(&self, timeout: Duration, at_ns: u64) -> Result<Option<Received>> {
        Ok(match self {
            Input::Setpoints(s) => s
                .recv_timeout(timeout)
                .await?
                .map(|m| Self::decode_setpoints(m, at_ns)),
            Input::Wrench(s) => s
                .recv_timeout(timeout)
                .await?
                .map(|m| Self::decode_wrench(m, at_ns)),
        })
    }

    fn topic(&self) -> &str {
        match self {
            Input::Setpoints(s) => s.topic(),
            Input::Wrench(s) => s.topic(),
        }
    }
}

struct Outputs {
    clock: Publisher<auv_msgs::rosgraph_msgs::Clock>,
    odometry: Publisher<auv_msgs::nav_msgs::Odometry>,
    dvl: Publisher<auv_msgs::geometry_msgs::TwistStamped>,
    imu: Publisher<auv_msgs::sensor_msgs::Imu>,
    events: Publisher<auv_msgs::auv::EpisodeEvent>,
    tf: Publisher<auv_msgs::tf2_msgs::TFMessage>,
}

impl Outputs {
    fn state(&self, sim: &Simulator, frames: &Frames) -> Result<()> {
        self.clock.publish(ros::clock(sim))?;
        self.odometry.publish(ros::odometry(sim, frames))?;
        self.dvl.publish(ros::dvl(sim, frames))?;
        self.imu.publish(ros::imu(sim, frames))?;
        self.tf.publish(ros::tf(sim, frames))?;
        Ok(())
    }

    fn event(&self, e: &Event, frames: &Frames) -> Result<()> {
        let name = format!("{:?}", e.kind);
        log::info!(
            "episode {} at {:.1} s: {name} (waypoint {})",
            e.episode_id,
            e.time_ns as f64 * 1e-9,
            e.waypoint_index
        );
        Ok(self.events.publish(ros::event(e, frames))?)
    }
}

/// The node's loop state.
struct SimNode {
    sim: Simulator,
    frames: Frames,
    outputs: Outputs,
    input: Input,
    reset: auv_runtime::ServiceServer<Trigger>,
    mode: Mode,
    last: Option<Received>,
    stale: bool,
    episodes_ended: u64,
    /// A new episode starts at the next control step (after an episode ended with
    /// auto_reset, or on ~/reset), so every stamp has exactly one state.
    reset_pending: bool,
}

pub fn run() -> Result<()> {
    let mut node = RosNode::from_env(NodeConfig {
        name: "girona_sim",
        namespace: "/girona500",
        params: params(),
    })?;
    if let Some(arg) = node.user_args().first() {
        bail!(
            "unexpected argument {arg:?}: girona_sim takes ROS parameters (-p name:=value) or --headless; see --help"
        );
    }
    let mode = match node.param_string("mode")?.as_str() {
        "realtime" => Mode::Realtime,
        "fast" => Mode::Fast,
        "lockstep" => Mode::Lockstep,
        other => bail!("parameter `mode` must be {MODES}, got {other:?}"),
    };
    let path = PathBuf::from(node.param_string("scenario")?);
    let scenario = Scenario::load(&path).context("parameter `scenario`")?;
    let seed = node.param_i64("seed")? as u64;
    let (sim, reset_event) = Simulator::new(scenario, seed)?;
    let frames = Frames::for_robot(&node.param_string("robot_name")?);
    let input = match node.param_string("command_input")?.as_str() {
        "setpoints" => Input::Setpoints(node.subscriber("thrusters/setpoints", qos::reliable(10))?),
        "wrench" => Input::Wrench(node.subscriber("thrusters/wrench", qos::reliable(10))?),
        other => bail!("parameter `command_input` must be setpoints or wrench, got {other:?}"),
    };
    let outputs = Outputs {
        clock: node.publisher("/clock", qos::reliable(10))?,
        odometry: node.publisher("ground_truth/odometry", qos::reliable(10))?,
        dvl: node.publisher("dvl/twist", qos::reliable(10))?,
        imu: node.publisher("imu/data", qos::reliable(10))?,
        events: node.publisher("episode/events", qos::reliable(100))?,
        tf: node.publisher("/tf", qos::reliable(100))?,
    };
    let reset = node.service_server::<Trigger>("~/reset")?;
    log::info!(
        "{} in {} ({:?} mode), thrusters {}; commands on {}",
        sim.scenario().vehicle.name,
        sim.scenario().describe(),
        mode,
        sim.thruster_names().join(", "),
        input.topic()
    );
    let mut state = SimNode {
        sim,
        frames,
        outputs,
        input,
        reset,
        mode,
        last: None,
        stale: true,
        episodes_ended: 0,
        reset_pending: false,
    };
    state.outputs.event(&reset_event, &state.frames)?;
    state.outputs.state(&state.sim, &state.frames)?;
    let result = node.run_until_stopped(state.run(&node));
    // Long enough for one of rustdds's slow heartbeats (1 s): on a lossy link the last
    // states are only repaired while the writer is alive.
    node.shutdown(Duration::from_millis(1200));
    match result {
        Some(r) => r,
        None => Ok(()),
    }
}

impl SimNode {
    async fn run(&mut self, node: &RosNode) -> Result<()> {
        let period_ns = self.sim.scenario().control_period_ns;
        let rate = node.param_f64("rate_factor")?;
        let mut anchor = (Instant::now(), self.sim.time_ns());
        loop {
            self.serve_resets(node)?;
            let command = match self.mode {
                Mode::Lockstep => self.lockstep_command(node).await?,
                Mode::Realtime | Mode::Fast => {
                    if self.mode == Mode::Realtime {
                        let due = anchor.0
                            + Duration::from_secs_f64(
                                (self.sim.time_ns() + period_ns - anchor.1) as f64 * 1e-9 / rate,
                            );
                        let now = Instant::now();
                        if now > due + Duration::from_secs(1) {
                            log::warn!(
                                "{:.1} s behind real time x{rate}: re-anchoring",
                                (now - due).as_secs_f64()
                            );
                            anchor = (now, self.sim.time_ns());
                        } else {
                            smol::Timer::at(due).await;
                        }
                    }
                    self.latest_command(node)?
                }
            };
            if self.reset_pending {
                self.start_next_episode(node)?;
                continue;
            }
            let events = match &command {
                Some(c) => self.sim.step(c.command())?,
                None => self.sim.step(Command::Setpoints(&self.zero()))?,
            };
            // Events before the state they are stamped with, as with RESET: a node that
            // has a state's messages has its events too (one participant sends in order).
            for e in &events {
                self.outputs.event(e, &self.frames)?;
            }
            self.outputs.state(&self.sim, &self.frames)?;
            if events.iter().any(|e| e.kind != EventKind::WaypointReached) {
                self.episodes_ended += 1;
                let max = node.param_i64("max_episodes")? as u64;
                if max > 0 && self.episodes_ended >= max {
                    log::info!("{max} episode(s) ended: stopping");
                    return Ok(());
                }
                self.reset_pending = node.param_bool("auto_reset")?;
            }
        }
    }

    fn zero(&self) -> Vec<f64> {
        vec![0.0; self.sim.thrusters().len()]
    }

    /// The seed of the next episode: `seed` + its index.
    fn next_seed(&self, node: &RosNode) -> Result<u64> {
        let next_id = self.sim.episode().id.wrapping_add(1);
        Ok(auv_sim::world::episode_seed(
            node.param_i64("seed")? as u64,
            next_id,
        ))
    }

    /// Spends one control period on the reset: time advances, then the new episode's
    /// state is published with its RESET event.
    fn start_next_episode(&mut self, node: &RosNode) -> Result<()> {
        let seed = self.next_seed(node)?;
        self.sim.step(Command::Setpoints(&self.zero()))?;
        let event = self.sim.reset(seed)?;
        self.reset_pending = false;
        self.last = None;
        // RESET before the new episode's first state: sensor nodes switch worlds on it.
        self.outputs.event(&event, &self.frames)?;
        self.outputs.state(&self.sim, &self.frames)?;
        Ok(())
    }

    fn serve_resets(&mut self, node: &RosNode) -> Result<()> {
        while let Some((id, _)) = self.reset.try_next_request()? {
            self.reset_pending = true;
            let response = TriggerResponse {
                success: true,
                message: format!(
                    "episode {} (seed {}) starts at the next control step",
                    self.sim.episode().id + 1,
                    self.next_seed(node)?
                ),
            };
            self.reset.respond(id, response)?;
        }
        Ok(())
    }

    /// Keeps a received command if the simulator accepts it; warns otherwise (the last
    /// safe command stays).
    fn accept(&mut self, r: Received) -> bool {
        match self.sim.validate(r.command()) {
            Ok(()) => {
                self.last = Some(r);
                true
            }
            Err(e) => {
                log::warn!("{}: {e}; keeping the last safe command", self.input.topic());
                false
            }
        }
    }

    /// Realtime and fast: the newest command, or none (zero thrust) if it is older
    /// than the timeout.
    fn latest_command(&mut self, node: &RosNode) -> Result<Option<Received>> {
        let now = self.sim.time_ns();
        while let Some(r) = self.input.try_recv(now)? {
            self.accept(r);
        }
        let timeout_ns = (node.param_f64("setpoint_timeout_s")? * 1e9) as u64;
        let fresh = self
            .last
            .as_ref()
            .is_some_and(|r| now.saturating_sub(r.at_ns) <= timeout_ns);
        if fresh && self.stale {
            log::info!(
                "commands on {} arriving: thrusters enabled",
                self.input.topic()
            );
        } else if !fresh && !self.stale && self.last.is_some() {
            log::warn!(
                "no command on {} for more than {} s: zero thrust until they return",
                self.input.topic(),
                timeout_ns as f64 * 1e-9
            );
        }
        self.stale = !fresh;
        Ok(if fresh { self.last.clone() } else { None })
    }

    /// Lockstep: waits for the command stamped with the current sim time.
    async fn lockstep_command(&mut self, node: &RosNode) -> Result<Option<Received>> {
        let now = self.sim.time_ns();
        let timeout = Duration::from_secs_f64(node.param_f64("lockstep_timeout_s")?);
        let mut waited = Instant::now();
        loop {
            match self
                .input
                .recv_timeout(timeout.saturating_sub(waited.elapsed()), now)
                .await?
            {
                Some(r) => match r.stamp_ns {
                    Some(t) if t == now => {
                        if self.accept(r) {
                            return Ok(self.last.clone());
                        }
                    }
                    Some(t) if t < now => {
                        log::debug!("lockstep: dropping a command for t = {t} ns (now {now})");
                    }
                    Some(t) => log::warn!(
                        "lockstep: command stamped {:.3} s is ahead of sim time {:.3} s; ignored",
                        t as f64 * 1e-9,
                        now as f64 * 1e-9
                    ),
                    None => log::warn!(
                        "lockstep: unstamped command on {} ignored (label thrusters@<sec>.<nanosec> \
                         or a header stamp is needed)",
                        self.input.topic()
                    ),
                },
                None => {
                    log::warn!(
                        "lockstep: no command stamped {:.3} s on {} within {:.1} s; \
                         re-publishing the state and waiting",
                        now as f64 * 1e-9,
                        self.input.topic(),
                        timeout.as_secs_f64()
                    );
                    self.outputs.state(&self.sim, &self.frames)?;
                    self.serve_resets(node)?;
                    waited = Instant::now();
                }
            }
        }
    }
}

pub fn print_help() {
    println!(
        "girona_sim: Girona 500 simulator node.\n\n\
         usage: girona_sim [--ros-args -p name:=value ...]\n\
         \x20      girona_sim --headless --duration S --setpoints a,b,c,d,e [--world FILE] [--json] [--csv FILE]\n\n\
         topics (in the node namespace, default /girona500):\n\
         \x20 in:  thrusters/setpoints (std_msgs/Float64MultiArray; label thrusters@<sec>.<nanosec> stamps it)\n\
         \x20      thrusters/wrench (geometry_msgs/WrenchStamped, with command_input:=wrench)\n\
         \x20 out: /clock, ground_truth/odometry, dvl/twist, imu/data, episode/events, /tf\n\
         service: ~/reset (std_srvs/Trigger)\n\nparameters:"
    );
    print!("{}", auv_runtime::params::help_table(&params()));
}
