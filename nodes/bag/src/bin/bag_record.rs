//! bag_record: records topics of the graph into a rosbag2 MCAP bag, like
//! `ros2 bag record`: the listed topics, or with `--all` every topic of a type this
//! stack knows (others are named in a warning), each with a subscription matching
//! what its publishers offer. Topics that appear later are picked up while recording.
//! Log times follow the node clock, so `use_sim_time:=true` stamps with /clock.
//! SIGINT/SIGTERM finish the bag cleanly; a SIGKILL leaves files that
//! `bag_info --reindex` and `bag_play` recover up to the last complete chunk, and a
//! chunk is closed at least every `--flush-period` (1 s), so a crash loses at most that.
//! The rules are `auv_bag::recorder`'s; this file parses options and receives.

use anyhow::{Context, bail};
use auv_bag::recorder::{RecordError, Recorder, Schedule, Selection};
use auv_bag::ros::RawSubscriber;
use auv_bag::{BagWriter, Compression, WriterOptions};
use auv_runtime::{NodeConfig, RosArgs, RosEnv, RosNode, SampleInfo, Shutdown};
use clap::{Arg, ArgAction, value_parser};
use futures::StreamExt;
use futures::future::Either;
use futures::stream::FuturesUnordered;
use std::collections::BTreeMap;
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
        .arg(
            Arg::new("custom-data")
                .long("custom-data")
                .value_name("KEY=VALUE")
                .action(ArgAction::Append)
                .help("a pair for metadata.yaml's custom_data, as ros2 bag record's (repeatable); the graph scripts note girona_sim's seed as auv.seed"),
        )
}

/// `--custom-data` pairs, refused by name when one has no `=` or an empty key.
fn custom_data(args: &clap::ArgMatches) -> anyhow::Result<BTreeMap<String, String>> {
    let mut data = BTreeMap::new();
    for pair in args.get_many::<String>("custom-data").into_iter().flatten() {
        match pair.split_once('=') {
            Some((key, value)) if !key.is_empty() => {
                data.insert(key.to_owned(), value.to_owned());
            }
            _ => bail!("--custom-data {pair:?}: expected KEY=VALUE"),
        }
    }
    Ok(data)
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
        custom_data: custom_data(&args)?,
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
    let selection = Selection {
        topics: wanted
            .iter()
            .map(|t| node.resolve_topic(t))
            .collect::<Result<_, _>>()?,
        all,
        depth,
    };
    let writer = BagWriter::create(&output, options)
        .with_context(|| format!("creating bag {}", output.display()))?;
    log::info!("recording into {}", output.display());
    let mut rec = Recorder::new(writer, selection);
    let started = Instant::now();
    let period = |s: f64| (s > 0.0).then(|| Duration::from_secs_f64(s));
    let mut schedule = Schedule::new(period(stats_period), period(flush_period), started);
    let clock = node.clock().clone();

    let result = shutdown.run_until(async {
        let mut pending = FuturesUnordered::new();
        while stop_after.is_none_or(|s| started.elapsed().as_secs_f64() < s) {
            let duties = schedule.due(Instant::now(), rec.message_count());
            if duties.discover {
                for index in rec.discover(&mut node)? {
                    pending.push(next(index, rec.subscription(index)));
                }
            }
            if duties.stats {
                eprintln!("bag_record: {}", rec.stats());
            }
            if duties.flush {
                rec.flush()?;
            }
            let tick = smol::Timer::after(Duration::from_millis(100));
            let next_message = pending.next();
            if let Either::Left((Some((index, received)), _)) =
                futures::future::select(std::pin::pin!(next_message), tick).await
            {
                pending.push(next(index, rec.subscription(index)));
                let log_ns = u64::try_from(clock.now_nanos()).unwrap_or(0);
                rec.take(index, received, log_ns)?;
            }
        }
        Ok::<(), RecordError>(())
    });
    let (messages, dropped, errors) = (rec.message_count(), rec.dropped_text(), rec.errors());
    match rec.finish() {
        Ok(meta) => eprintln!(
            "bag_record: wrote {} ({} messages in {} files, {dropped}, {errors} receive errors)",
            output.display(),
            meta.message_count,
            meta.files.len(),
        ),
        Err(e) => eprintln!(
            "bag_record: finishing {} after {messages} messages: {e}",
            output.display()
        ),
    }
    node.shutdown(Duration::from_millis(0));
    result.transpose()?;
    Ok(())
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
