//! bag_report: draws one episode of a bag as a PNG or SVG: the vehicle's track over the
//! world (obstacles, waypoints, pipe, rebuilt from the scenario and girona_sim's
//! seed), the reward per step with the episode's events, the centre-line offset,
//! and a strip of camera frames with the detected and true centre lines.

use anyhow::{Context, bail};
use auv_report::figure::{self, STRIP_FRAMES};
use auv_report::recording::{self, EpisodeChoice};
use auv_sim::scenario::{Scenario, WorldSpec};
use auv_sim::world::{World, episode_seed};
use clap::{Arg, value_parser};
use std::path::PathBuf;

fn cli() -> clap::Command {
    clap::Command::new("bag_report")
        .about("Draw one episode of a bag (track over the world, reward, camera frames) as a PNG or SVG")
        .arg(
            Arg::new("bag")
                .required(true)
                .value_parser(value_parser!(PathBuf))
                .help("bag directory or .mcap file"),
        )
        .arg(
            Arg::new("output")
                .short('o')
                .long("output")
                .required(true)
                .value_parser(value_parser!(PathBuf))
                .help("file to write: .png or .svg"),
        )
        .arg(
            Arg::new("scenario")
                .long("scenario")
                .value_parser(value_parser!(PathBuf))
                .help("scenario YAML the bag was recorded in (draws its world)"),
        )
        .arg(
            Arg::new("seed")
                .long("seed")
                .value_parser(value_parser!(u64))
                .help("girona_sim's seed parameter (needed for generated mazes)"),
        )
        .arg(
            Arg::new("episode")
                .long("episode")
                .value_parser(value_parser!(u32))
                .help("episode id to draw (default: the first in the bag)"),
        )
}

fn main() -> anyhow::Result<()> {
    let args = cli().get_matches();
    let bag = args.get_one::<PathBuf>("bag").expect("required");
    let output = args.get_one::<PathBuf>("output").expect("required");
    let choice = match args.get_one::<u32>("episode") {
        Some(&id) => EpisodeChoice::Id(id),
        None => EpisodeChoice::First,
    };
    let rec = recording::read(bag, choice, STRIP_FRAMES)
        .with_context(|| format!("reading {}", bag.display()))?;
    if rec.track.is_empty() && rec.rewards.is_empty() && rec.frames.is_empty() {
        bail!(
            "{}: nothing to draw: no ground_truth/odometry, reward or camera/image_raw messages{}",
            bag.display(),
            match rec.episode {
                Some(e) => format!(" in episode {e}"),
                None => String::new(),
            }
        );
    }
    let world = match args.get_one::<PathBuf>("scenario") {
        None => None,
        Some(path) => {
            let scenario =
                Scenario::load(path).with_context(|| format!("scenario {}", path.display()))?;
            let seed = match (args.get_one::<u64>("seed"), &scenario.spec.world) {
                (Some(&s), _) => s,
                (None, WorldSpec::GeneratedMaze { .. } | WorldSpec::GeneratedPipeline { .. }) => {
                    bail!(
                        "{} generates a new world every episode: give --seed (girona_sim's seed parameter)",
                        path.display()
                    )
                }
                (None, _) => 0,
            };
            let episode = episode_seed(seed, rec.episode.unwrap_or(0));
            Some(World::for_episode(&scenario.spec.world, episode)?.world)
        }
    };
    let name = bag
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let report = figure::Report {
        title: &name,
        world: world.as_ref(),
        rec: &rec,
    };
    auv_report::output::write(&report, output)?;
    for (topic, (n, first)) in &rec.undecodable {
        eprintln!("bag_report: {n} messages on {topic} could not be decoded (first: {first})");
    }
    println!(
        "bag_report: wrote {} ({} track points, {} rewards, {} events, {} of {} camera frames; episodes in bag: {:?})",
        output.display(),
        rec.track.len(),
        rec.rewards.len(),
        rec.events.len(),
        rec.frames.len(),
        rec.frame_count,
        rec.episodes
    );
    println!("{}", figure::summary(&rec));
    Ok(())
}
