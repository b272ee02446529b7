//! bag_record: records topics of the graph into a rosbag2 MCAP bag, like
//! `ros2 bag record`: the listed topics, or with `--all` every topic of a type this
//! stack knows (others are named in a warning), each with a subscription matching
//! what its publishers offer. Topics that appear later are picked up while recording.
//! Log times follow the node clock, so `use_sim_time:=true` stamps with /clock.
//! SIGINT/SIGTERM finish the bag cleanly; a SIGKILL leaves files that
//! `bag_info --reindex` and `bag_play` recover up to the last complete chunk, and a
//! chunk is closed at least every `--flush-period` (1 s), so a crash loses at most that.

use anyhow::{Context, bail};
use auv_bag::ros::{self, GraphTopic, RawSubscriber};
use auv_bag::{BagWriter, Compression, ThreadedWriter, TopicId, TopicSpec, WriterOptions, types};
use auv_runtime::{
    NodeConfig, RosArgs, RosEnv, RosNode, SampleInfo, SequenceGaps, Shutdown, Throttle, held_back,
};
use clap::{Arg, ArgAction, value_parser};
use futures::StreamExt;
use futures::stream::FuturesUnordered;
use std::collections::BTreeSet;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant};

fn cli() -> clap::Command {
    clap::Command::new("bag_record")
        .about("Record topics into a rosbag2 MCAP bag (then --ros-args as for any node)")
        .arg(
            Arg::new("topics")
                .num_args(0..)
                .help("topics to record (absolute or relative to the node's namespace)"),
        )
        .arg(
            Arg::new("all")
                .short('a')
                .long("all")
                .action(ArgAction::SetTrue)
                .help("record every discovered topic of a known type"),
        )
        .arg(
            Arg::new("output")
                .short('o')
                .long("output")
                .value_parser(value_parser!(PathBuf))
                .help("bag directory (default rosbag2_<unix time>)"),
        )
        .arg(
            Arg::new("compression")
                .long("compression")
                .default_value("none")
                .help("chunk compression: none, zstd or lz4"),
        )
        .arg(
            Arg::new("chunk-size")
                .long("chunk-size")
                .value_parser(value_parser!(u64))
                .default_value("786432")
                .help("chunk size [bytes]"),
        )
        .arg(
            Arg::new("max-bag-size")
                .long("max-bag-size")
                .value_parser(value_parser!(u64))
                .help("split files at this size [bytes]"),
        )
        .arg(
            Arg::new("max-bag-duration")
                .long("max-bag-duration")
                .value_parser(value_parser!(f64))
                .help("split files at this duration [s]"),
        )
        .arg(
            Arg::new("depth")
                .long("depth")
                .value_parser(value_parser!(usize))
                .help(
                    "subscription history depth for every topic (default: 1000 on reliable \
                     topics, 100 on best-effort, image and point-cloud ones)",
                ),
        )
        .arg(
            Arg::new("stats-period")
                .long("stats-period")
                .value_parser(value_parser!(f64))
                .default_value("5")
                .help("seconds between stats lines on stderr (0: none)"),
        )
        .arg(
            Arg::new("flush-period")
                .long("flush-period")
                .value_parser(value_parser!(f64))
                .default_value("1")
                .help("close the open chunk at least this often, so a crash (SIGKILL, power) loses at most this much [s] (0: only when full)"),
        )
        .arg(
            Arg::new("duration")
                .long("duration")
                .value_parser(value_parser!(f64))
                .help("stop after this many wall seconds"),
        )
}

struct Recording {
    /// Writes on its own thread: a slow disk never delays taking samples.
    writer: ThreadedWriter,
    ids: Vec<TopicId>,
    has_header: Vec<bool>,
    subs: Vec<Rc<dyn RawSubscriber>>,
    /// Topic names recorded, in the order of `subs`.
    topics: Vec<String>,
    warned: BTreeSet<String>,
    errors: u64,
    /// Per topic (as `subs`): messages the publishers sent that never reached the
    /// recorder.
    gaps: Vec<SequenceGaps>,
    /// Rate limit of the warning a loss gives as it happens.
    loss_warning: Throttle,
}

impl Recording {
    fn dropped(&self) -> u64 {
        self.gaps.iter().map(SequenceGaps::missed).sum()
    }

    /// "N dropped", and on which topics.
    fn dropped_text(&self) -> String {
        let per_topic: Vec<String> = self
            .topics
            .iter()
            .zip(&self.gaps)
            .filter(|(_, g)| g.missed() > 0)
            .map(|(name, g)| format!("{name} {}", g.missed()))
            .collect();
        match per_topic.is_empty() {
            true => format!("{} dropped", self.dropped()),
            false => format!("{} dropped: {}", self.dropped(), per_topic.join(", ")),
        }
    }
}

fn main() -> anyhow::Result<()> {
    let ros_args = RosArgs::parse(std::env::args().skip(1))?;
    let args = cli().try_get_matches_from(
        std::iter::once("bag_record".to_owned()).chain(ros_args.user.iter().cloned()),
    );
    let args = match args {
        Ok(a) => a,
        Err(e) => e.exit(),
    };
    let compression_name = args.get_one::<String>("compression").map_or("none", |s| s);
    let Some(compression) = Compression::parse(compression_name) else {
        bail!("--compression {compression_name:?}: expected none, zstd or lz4");
    };
    let wanted: Vec<String> = args
        .get_many::<String>("topics")
        .map(|t| t.cloned().collect())
        .unwrap_or_default();
    let all = args.get_flag("all");
    if wanted.is_empty() && !all {
        bail!("name topics to record, or --all");
    }
    let output = match args.get_one::<PathBuf>("output") {
        Some(p) => p.clone(),
        None => PathBuf::from(format!(
            "rosbag2_{}",
            auv_runtime::clock::wall_nanos() / 1_000_000_000
        )),
    };
    let options = WriterOptions {
        compression,
        chunk_size_bytes: args
            .get_one::<u64>("chunk-size")
            .copied()
            .unwrap_or(786_432),
        split_size_bytes: args.get_one::<u64>("max-bag-size").copied(),
        split_duration_ns: args
            .get_one::<f64>("max-bag-duration")
            .map(|s| (s * 1e9) as u64),
    };
    let depth = args.get_one::<usize>("depth").copied();
    let stats_period = args.get_one::<f64>("stats-period").copied().unwrap_or(5.0);
    let flush_period = args.get_one::<f64>("flush-period").copied().unwrap_or(1.0);
    if !(flush_period.is_finite() && flush_period >= 0.0) {
        bail!("--flush-period {flush_period}: must be 0 or more seconds");
    }
    let stop_after = args.get_one::<f64>("duration").copied();

    let env = RosEnv::from_env()?;
    let shutdown = Shutdown::on_signals()?;
    let config = NodeConfig {
        name: "bag_recorder",
        namespace: "/",
        params: vec![],
    };
    let mut node = RosNode::start(config, ros_args, env, shutdown.clone())?;
    let wanted: Vec<String> = wanted
        .iter()
        .map(|t| node.resolve_topic(t))
        .collect::<Result<_, _>>()?;
    // The node's own participant lists the graph.
    let graph = node.context().clone();

    let writer = BagWriter::create(&output, options)
        .with_context(|| format!("creating bag {}", output.display()))?;
    log::info!("recording into {}", output.display());
    let mut rec = Recording {
        writer: ThreadedWriter::new(writer),
        ids: Vec::new(),
        has_header: Vec::new(),
        subs: Vec::new(),
        topics: Vec::new(),
        warned: BTreeSet::new(),
        errors: 0,
        gaps: Vec::new(),
        loss_warning: Throttle::new(Duration::from_secs(5)),
    };
    let started = Instant::now();
    let clock = node.clock().clone();

    let result: anyhow::Result<()> = smol::block_on(async {
        let mut pending = FuturesUnordered::new();
        let mut last_discovery = Instant::now() - Duration::from_secs(10);
        let mut last_stats = Instant::now();
        let mut last_flush = (Instant::now(), 0);
        loop {
            if shutdown.is_requested()
                || stop_after.is_some_and(|s| started.elapsed().as_secs_f64() >= s)
            {
                break;
            }
            if last_discovery.elapsed() >= Duration::from_millis(500) {
                last_discovery = Instant::now();
                for topic in ros::graph_topics(&graph) {
                    let first = rec.subs.len();
                    add_topic(&mut node, &mut rec, &topic, &wanted, all, depth)?;
                    for (index, sub) in rec.subs.iter().enumerate().skip(first) {
                        pending.push(next(index, sub.clone()));
                    }
                }
            }
            if stats_period > 0.0 && last_stats.elapsed().as_secs_f64() >= stats_period {
                last_stats = Instant::now();
                eprintln!(
                    "bag_record: {} topics, {} messages, {:.1} MB, {}, {} receive errors",
                    rec.subs.len(),
                    rec.writer.message_count(),
                    rec.writer.payload_bytes() as f64 / 1e6,
                    rec.dropped_text(),
                    rec.errors
                );
            }
            let written = rec.writer.message_count();
            if flush_period > 0.0
                && written > last_flush.1
                && last_flush.0.elapsed().as_secs_f64() >= flush_period
            {
                rec.writer.flush()?;
                last_flush = (Instant::now(), written);
            }
            let tick = smol::Timer::after(Duration::from_millis(100));
            let next_message = pending.next();
            match futures::future::select(std::pin::pin!(next_message), tick).await {
                futures::future::Either::Left((Some((index, result)), _)) => {
                    pending.push(next(index, rec.subs[index].clone()));
                    match result {
                        Ok((data, info)) => {
                            let missed = rec.gaps[index].record(&info);
                            if missed > 0
                                && let Some(n) = rec.loss_warning.hit()
                            {
                                log::warn!(
                                    "{}: {missed} messages before sequence number {} never reached the recorder{}",
                                    rec.topics[index],
                                    info.sequence,
                                    held_back(n)
                                );
                            }
                            let log_ns = u64::try_from(clock.now_nanos()).unwrap_or(0);
                            let publish_ns = match rec.has_header[index] {
                                true => types::header_stamp_nanos(&data).unwrap_or(log_ns),
                                false => log_ns,
                            };
                            rec.writer.write(rec.ids[index], log_ns, publish_ns, data)?;
                        }
                        Err(e) => {
                            rec.errors += 1;
                            log::warn!("{e}");
                        }
                    }
                }
                futures::future::Either::Left((None, _)) | futures::future::Either::Right(_) => {}
            }
        }
        Ok(())
    });
    let messages = rec.writer.message_count();
    let dropped = rec.dropped_text();
    let finished = rec.writer.finish();
    match (&result, finished) {
        (_, Ok(meta)) => eprintln!(
            "bag_record: wrote {} ({} messages in {} files, {}, {} receive errors)",
            output.display(),
            meta.message_count,
            meta.files.len(),
            dropped,
            rec.errors
        ),
        (_, Err(e)) => eprintln!(
            "bag_record: finishing {} after {messages} messages: {e}",
            output.display()
        ),
    }
    node.shutdown(Duration::from_millis(0));
    result
}

/// The next message of subscriber `index`, owned so the set of pending receives can
/// grow while recording.
async fn next(
    index: usize,
    sub: Rc<dyn RawSubscriber>,
) -> (
    usize,
    Result<(Vec<u8>, SampleInfo), auv_runtime::RuntimeError>,
) {
    (index, sub.recv_raw().await)
}

fn add_topic(
    node: &mut RosNode,
    rec: &mut Recording,
    topic: &GraphTopic,
    wanted: &[String],
    all: bool,
    depth: Option<usize>,
) -> anyhow::Result<()> {
    if rec.topics.contains(&topic.name) || !(all || wanted.contains(&topic.name)) {
        return Ok(());
    }
    if !types::is_known(&topic.type_name) {
        if rec.warned.insert(topic.name.clone()) {
            log::warn!(
                "not recording {} ({}): type unknown to auv_msgs",
                topic.name,
                topic.type_name
            );
        }
        return Ok(());
    }
    let depth = depth.unwrap_or_else(|| ros::record_depth(topic));
    let qos = ros::request_for(&topic.offered, depth);
    let Some(sub) = ros::subscribe(node, &topic.name, &topic.type_name, qos) else {
        return Ok(());
    };
    let sub = sub?;
    let id = rec.writer.add_topic(TopicSpec {
        name: topic.name.clone(),
        type_name: topic.type_name.clone(),
        offered_qos: vec![topic.offered],
        schema_text: None,
    })?;
    log::info!(
        "recording {} ({}, history {depth})",
        topic.name,
        topic.type_name
    );
    rec.topics.push(topic.name.clone());
    rec.gaps.push(SequenceGaps::default());
    rec.ids.push(id);
    rec.has_header
        .push(types::starts_with_header(&topic.type_name));
    rec.subs.push(Rc::from(sub));
    Ok(())
}
