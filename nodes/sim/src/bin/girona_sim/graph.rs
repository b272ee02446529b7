//! girona_sim as a ROS 2 node: DDS around [`SimCore`], which decides when the
//! simulator steps and with which command (docs/architecture.md's simulator table).
//! This file reads parameters, subscribes, feeds the core every command and reset
//! request, waits until its next deadline, and publishes what it returns: /clock,
//! ground truth, DVL, IMU, episode events, /tf and (interface:=cola2) COLA2's
//! navigation.

use anyhow::{Context, Result, bail};
use auv_msgs::cola2_msgs;
use auv_msgs::geometry_msgs::WrenchStamped;
use auv_msgs::std_msgs::Float64MultiArray;
use auv_msgs::std_srvs::{Trigger, TriggerResponse};
use auv_runtime::{
    DELIVERY_WAIT, NodeConfig, ParamSpec, Publisher, RosNode, RuntimeError, ServiceServer,
    Subscriber, Switch, qos,
};
use auv_sim::core::{Interface, Mode, Output, Received, Settings, SimCore};
use auv_sim::navigator::LatLon;
use auv_sim::ros::Frames;
use auv_sim::{Scenario, Simulator};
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
            "setpoints (thrusters/setpoints, Float64MultiArray; interface:=cola2: \
             controller/thruster_setpoints, cola2_msgs/Setpoints), wrench (thrusters/wrench, \
             WrenchStamped in base_link, bypassing allocation) or, with interface:=cola2, \
             body_velocity (controller/body_velocity_req, cola2_msgs/BodyVelocityReq, \
             flown by a body-velocity controller of girona_sim's own)",
        ),
        ParamSpec::string("robot_name", "girona500", "frame prefix: <robot>/base_link"),
        ParamSpec::string(
            "interface",
            "native",
            "native, or cola2: also COLA2's navigator/navigation (cola2_msgs/NavSts), \
             commands on controller/thruster_setpoints (cola2_msgs/Setpoints) and the \
             controller/enable_thrusters and disable_thrusters services",
        ),
        ParamSpec::double(
            "origin_latitude_deg",
            41.7781,
            "cola2: latitude of the NED origin (NavSts origin) [deg]",
        )
        .range(-90.0, 90.0),
        ParamSpec::double(
            "origin_longitude_deg",
            3.0326,
            "cola2: longitude of the NED origin [deg]",
        )
        .range(-180.0, 180.0),
    ]
}

/// The command topic of `command_input` (or the COLA2 interface's).
enum Input {
    Setpoints(Subscriber<Float64MultiArray>),
    Wrench(Subscriber<WrenchStamped>),
    Cola2(Subscriber<cola2_msgs::Setpoints>),
    Velocity(Subscriber<cola2_msgs::BodyVelocityReq>),
}

impl Input {
    fn try_recv(&self) -> Result<Option<Received>, RuntimeError> {
        Ok(match self {
            Input::Setpoints(s) => s.try_recv()?.map(|m| Received::setpoints(&m)),
            Input::Wrench(s) => s.try_recv()?.map(|m| Received::wrench(&m)),
            Input::Cola2(s) => s.try_recv()?.map(|m| Received::cola2_setpoints(&m)),
            Input::Velocity(s) => s.try_recv()?.map(|m| Received::cola2_velocity(&m)),
        })
    }

    async fn recv_timeout(&self, timeout: Duration) -> Result<Option<Received>, RuntimeError> {
        Ok(match self {
            Input::Setpoints(s) => s
                .recv_timeout(timeout)
                .await?
                .map(|m| Received::setpoints(&m)),
            Input::Wrench(s) => s.recv_timeout(timeout).await?.map(|m| Received::wrench(&m)),
            Input::Cola2(s) => s
                .recv_timeout(timeout)
                .await?
                .map(|m| Received::cola2_setpoints(&m)),
            Input::Velocity(s) => s
                .recv_timeout(timeout)
                .await?
                .map(|m| Received::cola2_velocity(&m)),
        })
    }

    fn topic(&self) -> &str {
        match self {
            Input::Setpoints(s) => s.topic(),
            Input::Wrench(s) => s.topic(),
            Input::Cola2(s) => s.topic(),
            Input::Velocity(s) => s.topic(),
        }
    }
}

struct Outputs {
    clock: Publisher<auv_msgs::rosgraph_msgs::Clock>,
    odometry: Publisher<auv_msgs::nav_msgs::Odometry>,
    dvl: Publisher<auv_msgs::geometry_msgs::TwistStamped>,
    imu: Publisher<auv_msgs::sensor_msgs::Imu>,
    pressure: Publisher<auv_msgs::sensor_msgs::FluidPressure>,
    events: Publisher<auv_msgs::auv::EpisodeEvent>,
    tf: Publisher<auv_msgs::tf2_msgs::TFMessage>,
    navigation: Option<Publisher<cola2_msgs::NavSts>>,
}

struct Shell {
    core: SimCore,
    outputs: Outputs,
    input: Input,
    reset: ServiceServer<Trigger>,
    /// COLA2's controller/enable_thrusters and disable_thrusters.
    thrusters: Option<Switch>,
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
        "realtime" => Mode::Realtime {
            rate_factor: node.param_f64("rate_factor")?,
        },
        "fast" => Mode::Fast,
        "lockstep" => Mode::Lockstep {
            timeout: Duration::from_secs_f64(node.param_f64("lockstep_timeout_s")?),
        },
        other => bail!("parameter `mode` must be {MODES}, got {other:?}"),
    };
    let path = PathBuf::from(node.param_string("scenario")?);
    let scenario = Scenario::load(&path).context("parameter `scenario`")?;
    let seed = node.param_i64("seed")? as u64;
    let (sim, reset_event) = Simulator::new(scenario, seed)?;
    let frames = Frames::for_robot(&node.param_string("robot_name")?);
    let interface = match node.param_string("interface")?.as_str() {
        "native" => Interface::Native,
        "cola2" => Interface::Cola2 {
            origin: LatLon {
                latitude_deg: node.param_f64("origin_latitude_deg")?,
                longitude_deg: node.param_f64("origin_longitude_deg")?,
            },
        },
        other => bail!("parameter `interface` must be native or cola2, got {other:?}"),
    };
    let cola2 = interface != Interface::Native;
    let input = match node.param_string("command_input")?.as_str() {
        "setpoints" if cola2 => {
            Input::Cola2(node.subscriber("controller/thruster_setpoints", qos::reliable(10))?)
        }
        "setpoints" => Input::Setpoints(node.subscriber("thrusters/setpoints", qos::reliable(10))?),
        "wrench" => Input::Wrench(node.subscriber("thrusters/wrench", qos::reliable(10))?),
        "body_velocity" if cola2 => {
            Input::Velocity(node.subscriber("controller/body_velocity_req", qos::reliable(10))?)
        }
        "body_velocity" => bail!(
            "parameter `command_input` = \"body_velocity\" is COLA2's controller/body_velocity_req: \
             set interface:=cola2 too"
        ),
        other => bail!(
            "parameter `command_input` must be setpoints, wrench or body_velocity, got {other:?}"
        ),
    };
    let outputs = Outputs {
        clock: node.publisher("/clock", qos::reliable(10))?,
        odometry: node.publisher("ground_truth/odometry", qos::reliable(10))?,
        dvl: node.publisher("dvl/twist", qos::reliable(10))?,
        imu: node.publisher("imu/data", qos::reliable(10))?,
        pressure: node.publisher("pressure", qos::reliable(10))?,
        events: node.publisher("episode/events", qos::reliable(100))?,
        tf: node.publisher("/tf", qos::reliable(100))?,
        navigation: match cola2 {
            true => Some(node.publisher("navigator/navigation", qos::reliable(10))?),
            false => None,
        },
    };
    let reset = node.service_server::<Trigger>("~/reset")?;
    let thrusters = match cola2 {
        true => Some(Switch::new(
            &mut node,
            "controller/enable_thrusters",
            "controller/disable_thrusters",
        )?),
        false => None,
    };
    log::info!(
        "{} in {} ({} mode), thrusters {}; commands on {}",
        sim.scenario().vehicle.name,
        sim.scenario().describe(),
        node.param_string("mode")?,
        sim.thruster_names().join(", "),
        input.topic()
    );
    let settings = Settings {
        mode,
        interface,
        seed,
        setpoint_timeout_ns: (node.param_f64("setpoint_timeout_s")? * 1e9) as u64,
        auto_reset: node.param_bool("auto_reset")?,
        max_episodes: node.param_i64("max_episodes")? as u64,
        command_topic: input.topic().to_owned(),
    };
    let mut shell = Shell {
        core: SimCore::new(sim, &reset_event, frames, settings, Instant::now()),
        outputs,
        input,
        reset,
        thrusters,
    };
    let result = node.run_until_stopped(shell.run());
    // Long enough for one of rustdds's slow heartbeats (1 s): on a lossy link the last
    // states are only repaired while the writer is alive.
    node.shutdown(Duration::from_millis(1200));
    result.unwrap_or(Ok(()))
}

impl Shell {
    async fn run(&mut self) -> Result<()> {
        // The start's RESET and first state go out at once, not with the first step.
        let mut now = Instant::now();
        loop {
            let outputs = self.core.poll(now)?;
            if self.publish(outputs)? {
                return Ok(());
            }
            while let Some((id, _)) = self.reset.try_next_request()? {
                let message = self.core.on_reset_request();
                self.reset.respond(
                    id,
                    TriggerResponse {
                        success: true,
                        message,
                    },
                )?;
            }
            if let Some(t) = &self.thrusters {
                t.serve(|enable| self.core.on_thrusters_enabled(enable))?;
            }
            let deadline = self.core.next_deadline(Instant::now());
            if self.core.awaits_command() {
                let left = deadline.saturating_duration_since(Instant::now());
                match self.input.recv_timeout(left).await {
                    Ok(Some(r)) => self.core.on_command(r),
                    Ok(None) => {}
                    Err(e) => self.core.on_bad_input(&e, Instant::now()),
                }
            } else if deadline > Instant::now() {
                smol::Timer::at(deadline).await;
            }
            loop {
                match self.input.try_recv() {
                    Ok(Some(r)) => self.core.on_command(r),
                    Ok(None) => break,
                    Err(e) => self.core.on_bad_input(&e, Instant::now()),
                }
            }
            now = Instant::now();
        }
    }

    /// Publishes and logs what the core returned; true when it says to stop. Episode
    /// events are acknowledged by their subscribers before the state that follows them
    /// goes out: DDS orders delivery per topic only, and a node must not see the first
    /// state (or the scan made from it) of a new episode or waypoint before its event.
    fn publish(&self, outputs: Vec<Output>) -> Result<bool> {
        let mut event_sent = false;
        for output in outputs {
            match output {
                Output::State(s) => {
                    if std::mem::take(&mut event_sent)
                        && !self.outputs.events.wait_delivered(DELIVERY_WAIT)?
                    {
                        log::warn!(
                            "{}: an event was not acknowledged by every subscriber within \
                             {:.1} s; one may apply it a step late",
                            self.outputs.events.topic(),
                            DELIVERY_WAIT.as_secs_f64()
                        );
                    }
                    self.outputs.clock.publish(s.clock)?;
                    self.outputs.odometry.publish(s.odometry)?;
                    self.outputs.dvl.publish(s.dvl)?;
                    self.outputs.imu.publish(s.imu)?;
                    if let Some(p) = s.pressure {
                        self.outputs.pressure.publish(p)?;
                    }
                    self.outputs.tf.publish(s.tf)?;
                    if let (Some(p), Some(n)) = (&self.outputs.navigation, s.nav_sts) {
                        p.publish(n)?;
                    }
                }
                Output::Event(e) => {
                    self.outputs.events.publish(e)?;
                    event_sent = true;
                }
                Output::Log(level, line) => log::log!(level, "{line}"),
                Output::Stop => return Ok(true),
            }
        }
        Ok(false)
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
         \x20      interface:=cola2: controller/thruster_setpoints (cola2_msgs/Setpoints) instead\n\
         \x20 out: /clock, ground_truth/odometry, dvl/twist, imu/data, pressure, episode/events, /tf\n\
         \x20      interface:=cola2: also navigator/navigation (cola2_msgs/NavSts)\n\
         services: ~/reset (std_srvs/Trigger); interface:=cola2: controller/enable_thrusters,\n\
         \x20      controller/disable_thrusters (std_srvs/Trigger)\n\nparameters:"
    );
    print!("{}", auv_runtime::params::help_table(&params()));
}
