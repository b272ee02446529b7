//! bag_play: publishes a bag's messages with their original timing (log times), like
//! `ros2 bag play`: scaled by `--rate`, from `--start-offset`, optionally looping,
//! publishing /clock from bag time (`--clock HZ`), only some topics (`--topics`),
//! renamed (`--remap FROM:=TO`). Each topic is offered with the QoS its original
//! publisher offered. `~/pause`, `~/resume` and `~/toggle_paused` (std_srvs/Trigger)
//! pause and resume playback. Reads bags of any rosbag2 MCAP writer, and damaged bags
//! up to the damage. DDS keeps order only per writer, so a node subscribed to two
//! topics can receive a later message of one before an earlier one of the other;
//! `--ordered` waits for each message's acknowledgement before the next, so every
//! reliable subscriber receives the bag in its order (replay.sh uses it: decisions that
//! depend on an episode event arriving before the scan it precedes come out the same
//! every run).

use anyhow::{Context, bail};
use auv_bag::playback::{Playback, Step, Timeline};
use auv_bag::ros::{self, RawPublisher};
use auv_bag::{BagReader, QosProfile};
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::rosgraph_msgs::Clock;
use auv_msgs::std_srvs::{Trigger, TriggerResponse};
use auv_runtime::{
    DELIVERY_WAIT, NodeConfig, RosArgs, RosEnv, RosNode, ServiceServer, Shutdown, qos,
};
use clap::{Arg, ArgAction, value_parser};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn cli() -> clap::Command {
    clap::Command::new("bag_play")
        .about("Play a rosbag2 MCAP bag into the graph (then --ros-args as for any node)")
        .arg(
            Arg::new("bag")
                .required(true)
                .value_parser(value_parser!(PathBuf)),
        )
        .arg(
            Arg::new("rate")
                .short('r')
                .long("rate")
                .value_parser(value_parser!(f64))
                .default_value("1")
                .help("playback speed factor"),
        )
        .arg(
            Arg::new("clock")
                .long("clock")
                .value_parser(value_parser!(f64))
                .help("publish /clock from bag time at this rate [Hz]"),
        )
        .arg(
            Arg::new("loop")
                .short('l')
                .long("loop")
                .action(ArgAction::SetTrue)
                .help("play again from the start when done"),
        )
        .arg(
            Arg::new("start-offset")
                .long("start-offset")
                .value_parser(value_parser!(f64))
                .default_value("0")
                .help("skip this many seconds of the bag"),
        )
        .arg(
            Arg::new("topics")
                .long("topics")
                .num_args(1..)
                .help("play only these topics"),
        )
        .arg(
            Arg::new("remap")
                .long("remap")
                .num_args(1..)
                .help("FROM:=TO topic renames"),
        )
        .arg(
            Arg::new("delay")
                .long("delay")
                .value_parser(value_parser!(f64))
                .default_value("1")
                .help("seconds to let subscribers match before the first message"),
        )
        .arg(
            Arg::new("ordered")
                .long("ordered")
                .action(ArgAction::SetTrue)
                .help(
                    "deliver across topics in bag order: each message waits until every \
                     reliable subscriber acknowledged the one before (at most 1.5 s)",
                ),
        )
        .arg(
            Arg::new("start-paused")
                .long("start-paused")
                .action(ArgAction::SetTrue)
                .help("wait for ~/resume before playing"),
        )
}

struct Controls {
    pause: ServiceServer<Trigger>,
    resume: ServiceServer<Trigger>,
    toggle: ServiceServer<Trigger>,
}

impl Controls {
    fn serve(&self, timeline: &mut Timeline) -> anyhow::Result<()> {
        let now = Instant::now();
        let reply = |changed: bool, what: &str| TriggerResponse {
            success: changed,
            message: if changed {
                what.to_owned()
            } else {
                format!("already {what}")
            },
        };
        self.pause
            .serve_pending(|_| reply(timeline.set_paused(true, now), "paused"))?;
        self.resume
            .serve_pending(|_| reply(timeline.set_paused(false, now), "playing"))?;
        self.toggle.serve_pending(|_| {
            let pause = !timeline.is_paused();
            reply(
                timeline.set_paused(pause, now),
                if pause { "paused" } else { "playing" },
            )
        })?;
        Ok(())
    }
}

fn main() -> anyhow::Result<()> {
    let ros_args = RosArgs::parse(std::env::args().skip(1))?;
    let args = cli().try_get_matches_from(
        std::iter::once("bag_play".to_owned()).chain(ros_args.user.iter().cloned()),
    );
    let args = match args {
        Ok(a) => a,
        Err(e) => e.exit(),
    };
    let path = args
        .get_one::<PathBuf>("bag")
        .context("a bag is required")?;
    let rate = args.get_one::<f64>("rate").copied().unwrap_or(1.0);
    if !(rate.is_finite() && rate > 0.0) {
        bail!("--rate must be a positive number, got {rate}");
    }
    let clock_hz = args.get_one::<f64>("clock").copied();
    let offset_s = args.get_one::<f64>("start-offset").copied().unwrap_or(0.0);
    let only: Option<Vec<String>> = args
        .get_many::<String>("topics")
        .map(|t| t.cloned().collect());
    let mut remaps = BTreeMap::new();
    for r in args.get_many::<String>("remap").into_iter().flatten() {
        let Some((from, to)) = r.split_once(":=") else {
            bail!("--remap {r:?}: expected FROM:=TO");
        };
        remaps.insert(from.to_owned(), to.to_owned());
    }

    let reader = BagReader::open(path).with_context(|| format!("opening {}", path.display()))?;
    let summary = reader.summarize()?;
    for p in &summary.problems {
        log::warn!("{p}");
    }
    let (Some(first_ns), Some(_)) = (summary.start_ns, summary.end_ns) else {
        bail!("{}: no messages to play", path.display());
    };

    let env = RosEnv::from_env()?;
    let shutdown = Shutdown::on_signals()?;
    let config = NodeConfig {
        name: "rosbag2_player",
        namespace: "/",
        params: vec![],
    };
    let mut node = RosNode::start(config, ros_args, env, shutdown.clone())?;
    let mut publishers: BTreeMap<String, Box<dyn RawPublisher>> = BTreeMap::new();
    for topic in &summary.topics {
        if only.as_ref().is_some_and(|o| !o.contains(&topic.name)) {
            continue;
        }
        let target = remaps.get(&topic.name).unwrap_or(&topic.name);
        let offered = topic
            .offered_qos
            .first()
            .copied()
            .unwrap_or_else(QosProfile::publisher_default);
        match ros::publisher(
            &mut node,
            target,
            &topic.type_name,
            ros::to_middleware(&offered),
        ) {
            Some(p) => {
                publishers.insert(topic.name.clone(), p?);
            }
            None => log::warn!(
                "not playing {} ({}): type unknown to auv_msgs",
                topic.name,
                topic.type_name
            ),
        }
    }
    let clock_pub = match clock_hz {
        Some(_) => Some(node.publisher::<Clock>("/clock", qos::reliable(10))?),
        None => None,
    };
    let controls = Controls {
        pause: node.service_server::<Trigger>("~/pause")?,
        resume: node.service_server::<Trigger>("~/resume")?,
        toggle: node.service_server::<Trigger>("~/toggle_paused")?,
    };
    let delay = args.get_one::<f64>("delay").copied().unwrap_or(1.0);
    std::thread::sleep(Duration::from_secs_f64(delay.max(0.0)));

    let start_ns = first_ns + (offset_s.max(0.0) * 1e9) as u64;
    let clock_period = clock_hz.map(|hz| Duration::from_secs_f64(1.0 / hz.max(0.001)));
    let ordered = args.get_flag("ordered");
    let mut published = 0u64;
    // Wall time from the first message published to the last.
    let mut playing: Option<(Instant, Instant)> = None;
    let mut errors = 0u64;
    let mut unacknowledged = 0u64;
    loop {
        let mut timeline = Timeline::new(rate, start_ns, Instant::now());
        if args.get_flag("start-paused") && published == 0 {
            timeline.set_paused(true, Instant::now());
        }
        let mut playback = Playback::new(timeline, clock_period);
        let mut failure: Option<anyhow::Error> = None;
        let report = reader.read(|m| {
            if m.log_time_ns < start_ns {
                return ControlFlow::Continue(());
            }
            let Some(publisher) = publishers.get(m.topic()) else {
                return ControlFlow::Continue(());
            };
            // Wait for the message's time, serving pause requests and /clock meanwhile.
            loop {
                if shutdown.is_requested() {
                    return ControlFlow::Break(());
                }
                if let Err(e) = controls.serve(&mut playback.timeline) {
                    failure = Some(e);
                    return ControlFlow::Break(());
                }
                match playback.next(m.log_time_ns, Instant::now()) {
                    Step::Publish => break,
                    Step::Wait(d) => std::thread::sleep(d),
                    Step::Clock(ns) => {
                        let clock = Clock {
                            clock: Time::from_nanos(ns as i64),
                        };
                        if let Some(Err(e)) = clock_pub.as_ref().map(|p| p.publish(clock)) {
                            log::warn!("{e}");
                        }
                    }
                }
            }
            match publisher.publish_raw(m.data) {
                Ok(()) => {
                    published += 1;
                    let now = Instant::now();
                    playing = Some((playing.map_or(now, |(first, _)| first), now));
                }
                Err(e) => {
                    errors += 1;
                    log::warn!("{} at {}: {e}", m.topic(), m.location());
                }
            }
            if ordered {
                match publisher.wait_delivered(DELIVERY_WAIT) {
                    Ok(true) => {}
                    Ok(false) => {
                        if unacknowledged == 0 {
                            log::warn!(
                                "{} at {}: not acknowledged by every subscriber within {:.1} \
                                 s; playing on (the count is in the final line)",
                                m.topic(),
                                m.location(),
                                DELIVERY_WAIT.as_secs_f64()
                            );
                        }
                        unacknowledged += 1;
                    }
                    Err(e) => log::warn!("{e}"),
                }
            }
            ControlFlow::Continue(())
        })?;
        if let Some(e) = failure {
            return Err(e);
        }
        if report.stopped || !args.get_flag("loop") || shutdown.is_requested() {
            break;
        }
        log::info!("looping: {published} messages so far");
    }
    let late = match ordered {
        true => format!(", {unacknowledged} not acknowledged in time"),
        false => String::new(),
    };
    let seconds = playing.map_or(0.0, |(first, last)| (last - first).as_secs_f64());
    eprintln!(
        "bag_play: published {published} messages in {seconds:.2} s ({errors} refused{late})"
    );
    node.shutdown(Duration::from_millis(500));
    Ok(())
}
