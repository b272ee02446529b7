//! bag_report on the sample bags: what it reads of each, that the picture holds the
//! track, the world and the camera strip, and that bad requests get clear errors.

use auv_report::figure;
use auv_report::output::{self, Raster};
use auv_report::recording::{self, EpisodeChoice};
use auv_sim::Scenario;
use auv_sim::world::{World, episode_seed};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn draw(world: Option<&World>, rec: &recording::Recording) -> Raster {
    let report = figure::Report {
        title: "T",
        world,
        rec,
    };
    output::raster(&report).unwrap()
}

#[test]
fn an_obstacle_episode_is_read_and_drawn_over_its_maze() {
    let bag = root().join("bags/obstacle_stochastic");
    let rec = recording::read(&bag, EpisodeChoice::Id(1), 6).unwrap();
    assert_eq!(rec.episodes, vec![0, 1]);
    assert_eq!(rec.episode, Some(1));
    // Episode 1 of the bag: two waypoints, then a collision (bags/README.md).
    let kinds: Vec<u8> = rec.events.iter().map(|(_, e)| e.kind).collect();
    assert_eq!(
        kinds,
        vec![0, 1, 1, 2],
        "RESET, 2 x WAYPOINT_REACHED, COLLISION"
    );
    assert!(rec.track.len() > 900 && rec.track.len() == rec.rewards.len());
    assert!(
        rec.track.windows(2).all(|w| w[0].0 < w[1].0),
        "in time order"
    );
    assert!(rec.frames.is_empty() && rec.undecodable.is_empty());
    let scenario = Scenario::load(&root().join("scenarios/maze_simple.yaml")).unwrap();
    let world = World::for_episode(&scenario.spec.world, episode_seed(5000, 1))
        .unwrap()
        .world;
    let c = draw(Some(&world), &rec);
    assert!(
        c.count([31, 119, 180]) > 1000,
        "the track (and reward) in blue"
    );
    assert!(c.count([110, 110, 110]) > 1000, "the obstacles in grey");
    assert!(c.count([214, 39, 40]) > 20, "the collision marker in red");
    assert!(figure::summary(&rec).starts_with("episode 1: collision, 99.6 s"));
}

#[test]
fn a_pipeline_bag_gives_frames_with_both_centre_lines() {
    let bag = root().join("bags/pipeline_straight");
    let rec = recording::read(&bag, EpisodeChoice::First, 6).unwrap();
    assert_eq!(rec.episode, None, "no episode events: the whole bag");
    assert_eq!((rec.frame_count, rec.frames.len()), (20, 6));
    for f in &rec.frames {
        assert_eq!((f.width, f.height, f.rgb.len()), (320, 240, 320 * 240 * 3));
        assert!(f.detected.as_ref().is_some_and(|l| l.detected));
        assert!(f.truth.as_ref().is_some_and(|l| l.detected));
    }
    assert_eq!(rec.lines.len(), 20);
    let c = draw(None, &rec);
    assert!(c.count([230, 30, 30]) > 500, "detected lines in red");
    assert!(
        c.count([40, 220, 40]) > 500,
        "true lines in green beside them"
    );
}

#[test]
fn bad_requests_are_named() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_bag_report"))
            .args(args)
            .current_dir(root())
            .env_remove("RUST_BACKTRACE")
            .output()
            .unwrap();
        assert!(!out.status.success(), "{args:?} succeeded");
        String::from_utf8_lossy(&out.stderr).into_owned()
    };
    let png = std::env::temp_dir().join(format!("auv_report_{}.png", std::process::id()));
    let png = png.to_str().unwrap();
    let e = run(&["bags/obstacle_stochastic", "-o", png, "--episode", "7"]);
    assert!(
        e.contains("episode 7 is not in the bag (it has events of episodes [0, 1])"),
        "{e}"
    );
    let e = run(&[
        "bags/obstacle_stochastic",
        "-o",
        png,
        "--scenario",
        "scenarios/maze_generated.yaml",
    ]);
    assert!(
        e.contains("generates a new world every episode: give --seed"),
        "{e}"
    );
    let e = run(&["bags/nope", "-o", png]);
    assert!(
        e.contains("bags/nope is neither a bag directory nor an .mcap file"),
        "{e}"
    );
    assert!(!Path::new(png).exists());
}
