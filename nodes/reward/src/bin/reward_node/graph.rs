//! The node: DDS around [`RewardCore`], which decides everything (one reward per
//! sensor message of its mode, stamped like it, from the twist of that stamp; no
//! reward rather than a wrong one; docs/architecture.md's reward table). This file
//! reads parameters, subscribes, feeds the core every message with its arrival time,
//! waits for what the core waits for, and publishes and logs what it returns.

use super::settings;
use anyhow::{Result, bail};
use auv_msgs::auv::{CenterLine, EpisodeEvent, Reward};
use auv_msgs::cola2_msgs::NavSts;
use auv_msgs::geometry_msgs::TwistStamped;
use auv_msgs::sensor_msgs::Image;
use auv_reward::core::{Input, Output, RewardCore, Settings, Topics};
use auv_runtime::feed::{BadInput, BeaconSubs, FrameSub, drain_into, recv_into};
use auv_runtime::{NodeConfig, ParamSpec, Publisher, RosNode, Subscriber, qos};
use std::time::{Duration, Instant};

fn params() -> Vec<ParamSpec> {
    let d = Settings::default();
    let mut p = vec![
        ParamSpec::string(
            "mode",
            "pipeline",
            "pipeline (camera, eq. 7) or obstacle (sonar, eq. 5-6)",
        ),
        ParamSpec::bool(
            "debug_image",
            d.debug_image,
            "publish hough/debug_image (pipeline mode)",
        ),
        ParamSpec::double(
            "twist_timeout_s",
            d.twist_timeout.as_secs_f64(),
            "a twist further than this from a sensor stamp is stale: no reward, s",
        )
        .range(0.0, 3600.0),
        ParamSpec::double(
            "sync_wait_s",
            d.sync_wait.as_secs_f64(),
            "how long a reward waits for the twist stamped like its sensor message (and, with \
             the approach term, for beacon/progress to reach that stamp, or without it for \
             that stamp's fix) before using what it has (wall clock); lockstep runs can wait \
             as long as the simulator does, so a late message never moves a term to another \
             step, s",
        )
        .range(0.0, 3600.0),
        ParamSpec::string(
            "interface",
            "native",
            "velocities in: native (dvl/twist) or cola2 (COLA2's navigator/navigation, \
             cola2_msgs/NavSts)",
        ),
        ParamSpec::double(
            "progress_period_s",
            d.progress_period.map_or(0.0, |p| p.as_secs_f64()),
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
         \x20 in:  dvl/twist (interface:=cola2: navigator/navigation), episode/events, and\n\
         \x20      camera/image_raw (pipeline) or sonar/scan (obstacle),\n\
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
    let pipeline = match mode.as_str() {
        "pipeline" => true,
        "obstacle" => false,
        _ => bail!("parameter `mode` = {mode:?}: expected pipeline or obstacle"),
    };
    let period_s = node.param_f64("progress_period_s")?;
    let debug_image = node.param_bool("debug_image")?;
    let settings = Settings {
        twist_timeout: Duration::from_secs_f64(node.param_f64("twist_timeout_s")?),
        sync_wait: Duration::from_secs_f64(node.param_f64("sync_wait_s")?),
        debug_image: pipeline && debug_image,
        progress_period: (period_s > 0.0).then(|| Duration::from_secs_f64(period_s)),
    };
    let sensor = FrameSub::new(&mut node, pipeline)?;
    let twist = match node.param_string("interface")?.as_str() {
        "native" => Velocities::Native(node.subscriber("dvl/twist", qos::reliable(10))?),
        "cola2" => Velocities::Cola2(node.subscriber("navigator/navigation", qos::reliable(10))?),
        other => bail!("parameter `interface` = {other:?}: expected native or cola2"),
    };
    let topics = Topics {
        sensor: sensor.topic().to_owned(),
        twist: twist.topic().to_owned(),
        beacon: node.resolve_topic("beacon/relative")?,
    };
    let now = Instant::now();
    let core = match pipeline {
        true => RewardCore::pipeline(&config, settings, topics, now)?,
        false => RewardCore::obstacle(&config, settings, topics, now),
    };
    let beacon = BeaconSubs::new(&mut node, core.wants_beacon())?;
    let mut shell = Shell {
        core,
        sensor,
        twist,
        events: node.subscriber("episode/events", qos::reliable(100))?,
        beacon,
        // Deeper than the control topics: recorders and trainers read it, and one
        // that stalls must not lose rewards.
        rewards: node.publisher("reward", qos::reliable(qos::RECORDED_DEPTH))?,
        lines: match pipeline {
            true => Some(node.publisher("hough/center_line", qos::reliable(10))?),
            false => None,
        },
        debug: match pipeline && debug_image {
            true => Some(node.publisher("hough/debug_image", qos::reliable(5))?),
            false => None,
        },
        events_out: match pipeline {
            true => Some(node.publisher("episode/events", qos::reliable(100))?),
            false => None,
        },
    };
    let beacon = shell.beacon.as_ref().map_or(String::new(), |b| {
        format!(", {} (approach term)", b.fixes.topic())
    });
    let outputs = match &shell.lines {
        Some(lines) => format!(
            "{}, {}{}",
            shell.rewards.topic(),
            lines.topic(),
            if debug_image {
                ", hough/debug_image"
            } else {
                ""
            }
        ),
        None => shell.rewards.topic().to_owned(),
    };
    log::info!("{mode} mode: {}{beacon} -> {outputs}", shell.sensor.topic());
    let result = node.run_until_stopped(shell.run());
    node.shutdown(Duration::from_millis(200));
    result.unwrap_or(Ok(()))
}

/// Undecodable messages go to the core's rate-limited warning.
const BAD: BadInput<RewardCore> = RewardCore::on_bad_input;

/// Where the velocities come from (`interface`).
enum Velocities {
    Native(Subscriber<TwistStamped>),
    Cola2(Subscriber<NavSts>),
}

impl Velocities {
    fn topic(&self) -> &str {
        match self {
            Velocities::Native(s) => s.topic(),
            Velocities::Cola2(s) => s.topic(),
        }
    }
}

struct Shell {
    core: RewardCore,
    sensor: FrameSub,
    twist: Velocities,
    events: Subscriber<EpisodeEvent>,
    beacon: Option<BeaconSubs>,
    rewards: Publisher<Reward>,
    lines: Option<Publisher<CenterLine>>,
    debug: Option<Publisher<Image>>,
    events_out: Option<Publisher<EpisodeEvent>>,
}

/// How long the shell waits for a sensor message before looking at its other
/// inputs again (nothing is due meanwhile).
const IDLE: Duration = Duration::from_secs(1);

impl Shell {
    async fn run(&mut self) -> Result<()> {
        loop {
            let now = Instant::now();
            let left = self
                .core
                .next_deadline()
                .map_or(IDLE, |d| d.saturating_duration_since(now));
            match self.core.awaited() {
                Some(input) => self.wait_for(input, left).await,
                None => match self.sensor.next(left).await {
                    Ok(Some(sensor)) => {
                        let now = Instant::now();
                        self.feed();
                        self.core.on_sensor(sensor, now);
                    }
                    Ok(None) => {}
                    Err(e) => self.core.on_bad_input(&e, Instant::now()),
                },
            }
            self.feed();
            for output in self.core.poll(Instant::now()) {
                self.publish(output)?;
            }
        }
    }

    fn publish(&self, output: Output) -> Result<()> {
        match (output, &self.lines, &self.debug, &self.events_out) {
            (Output::Reward(r), ..) => self.rewards.publish(r)?,
            (Output::CenterLine(c), Some(lines), ..) => lines.publish(c)?,
            (Output::DebugImage(i), _, Some(debug), _) => debug.publish(i)?,
            (Output::Event(e), .., Some(events)) => events.publish(e)?,
            (Output::Log(level, line), ..) => log::log!(level, "{line}"),
            (other, ..) => bail!("reward core gave {other:?} in a mode without its topic"),
        }
        Ok(())
    }

    /// Waits up to `left` for the next message of `input`.
    async fn wait_for(&mut self, input: Input, left: Duration) {
        let core = &mut self.core;
        match (input, &self.beacon) {
            (Input::Twist, _) => match &self.twist {
                Velocities::Native(t) => recv_into(t, left, core, RewardCore::on_twist, BAD).await,
                Velocities::Cola2(n) => {
                    recv_into(n, left, core, |c, m, t| c.on_navigation(&m, t), BAD).await
                }
            },
            (Input::BeaconProgress, Some(b)) => {
                let feed = RewardCore::on_beacon_progress;
                recv_into(&b.progress, left, core, feed, BAD).await
            }
            (Input::BeaconFix, Some(b)) => {
                recv_into(&b.fixes, left, core, RewardCore::on_beacon_fix, BAD).await
            }
            (_, None) => {}
        }
    }

    /// Gives the core every message waiting on the other topics.
    fn feed(&mut self) {
        let core = &mut self.core;
        drain_into(&self.events, core, |c, m, _| c.on_event(m), BAD);
        match &self.twist {
            Velocities::Native(t) => drain_into(t, core, RewardCore::on_twist, BAD),
            Velocities::Cola2(n) => drain_into(n, core, |c, m, t| c.on_navigation(&m, t), BAD),
        }
        if let Some(b) = &self.beacon {
            drain_into(&b.fixes, core, RewardCore::on_beacon_fix, BAD);
            drain_into(&b.progress, core, RewardCore::on_beacon_progress, BAD);
        }
    }
}
