//! bag_record and bag_play in DDS graphs (inside the private network namespace of
//! launch_scripts/netns.sh): girona_sim recorded, the bag checked, replayed into a
//! fresh graph where a subscriber gets the same messages in order with the original
//! relative timing; and a recorder killed with SIGKILL leaves a recoverable bag.
//! girona_sim comes from the same target dir (`auv_tests::harness::workspace_binary`).

mod common;

use auv_bag::{BagReader, Problem, check_bag, reindex::reindex};
use auv_msgs::nav_msgs::Odometry;
use auv_runtime::{DiscoveryRange, NodeConfig, RosArgs, RosEnv, RosNode, Shutdown, qos};
use auv_tests::harness::*;
use common::*;
use std::ops::ControlFlow;
use std::path::Path;
use std::time::{Duration, Instant};

const RECORD: &str = env!("CARGO_BIN_EXE_bag_record");
const PLAY: &str = env!("CARGO_BIN_EXE_bag_play");
const INFO: &str = env!("CARGO_BIN_EXE_bag_info");
const ODOM: &str = "/girona500/ground_truth/odometry";

fn start_sim(domain: u16) -> Guard {
    let mut cmd = ros_command(workspace_binary("girona_sim"), domain);
    cmd.arg("--ros-args").args(["-p", "mode:=realtime"]).args([
        "-p",
        &format!(
            "scenario:={}",
            repo_root().join("scenarios/maze_simple.yaml").display()
        ),
    ]);
    Guard::spawn("girona_sim", &mut cmd)
}

fn record(domain: u16, bag: &Path, extra: &[&str]) -> Guard {
    let mut cmd = ros_command(RECORD, domain);
    cmd.arg("-o")
        .arg(bag)
        .args(extra)
        .args(["--stats-period", "1"]);
    Guard::spawn("bag_record", &mut cmd)
}

fn odometry_in(bag: &Path) -> Vec<(u64, Odometry)> {
    let mut out = Vec::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            if m.topic() == ODOM {
                out.push((m.log_time_ns, auv_msgs::decode::<Odometry>(m.data).unwrap()));
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    out
}

#[test]
fn record_check_and_replay_into_a_fresh_graph() {
    require_private_netns();
    let bag = scratch("graph_round_trip").join("sim_bag");
    let domain = fresh_domain();
    let sim = start_sim(domain);
    let recorder = record(domain, &bag, &["--all"]);
    std::thread::sleep(Duration::from_secs(6));
    let out = recorder.interrupt(Duration::from_secs(10));
    assert!(out.status.success(), "{}", describe("bag_record", &out));
    drop(sim);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("bag_record: wrote"), "{stderr}");
    // Reliable topics from a local publisher: nothing lost (sequence numbers checked).
    assert!(stderr.contains(" 0 dropped, 0 receive errors)"), "{stderr}");

    let info = std::process::Command::new(INFO)
        .arg(&bag)
        .arg("--check")
        .output()
        .unwrap();
    assert!(info.status.success(), "{}", describe("bag_info", &info));
    let text = String::from_utf8_lossy(&info.stdout);
    assert!(
        text.contains(ODOM) && text.contains("nav_msgs/msg/Odometry"),
        "{text}"
    );
    let check = check_bag(&BagReader::open(&bag).unwrap()).unwrap();
    assert!(check.is_clean(), "{check:?}");
    let recorded = odometry_in(&bag);
    assert!(
        recorded.len() >= 20,
        "only {} odometry messages",
        recorded.len()
    );

    // Replay into a fresh domain with nobody else in it.
    let domain = fresh_domain();
    let env = RosEnv {
        domain_id: domain,
        range: DiscoveryRange::Localhost,
    };
    let config = NodeConfig {
        name: "replay_listener",
        namespace: "/",
        params: vec![],
    };
    let mut node = RosNode::start(
        config,
        RosArgs::parse(Vec::new()).unwrap(),
        env,
        Shutdown::default(),
    )
    .unwrap();
    let sub = node
        .subscriber::<Odometry>(ODOM, qos::reliable(100))
        .unwrap();
    let mut play = ros_command(PLAY, domain);
    play.arg(&bag).args(["--delay", "2"]);
    let player = Guard::spawn("bag_play", &mut play);
    let mut got: Vec<(Instant, Odometry)> = Vec::new();
    let deadline = Instant::now() + Duration::from_secs(30);
    smol::block_on(async {
        while got.len() < recorded.len() && Instant::now() < deadline {
            if let Some(m) = sub.recv_timeout(Duration::from_millis(500)).await.unwrap() {
                got.push((Instant::now(), m));
            }
        }
    });
    let out = player.wait(Duration::from_secs(20));
    assert!(out.status.success(), "{}", describe("bag_play", &out));
    assert_eq!(got.len(), recorded.len(), "every odometry message replayed");
    for (k, ((_, a), (_, b))) in got.iter().zip(&recorded).enumerate() {
        assert_eq!(a, b, "message {k} differs or is out of order");
    }
    // Relative timing: receive times follow the recorded log times.
    let (t0, r0) = (got[0].0, recorded[0].0);
    let worst = got
        .iter()
        .zip(&recorded)
        .map(|((t, _), (log, _))| {
            let played = t.duration_since(t0).as_secs_f64();
            let original = (log - r0) as f64 / 1e9;
            (played - original).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "replay timing off by up to {worst:.3} s");
    eprintln!(
        "replayed {} odometry messages, worst timing error {:.1} ms",
        got.len(),
        worst * 1e3
    );
}

#[test]
fn a_killed_recorder_leaves_a_recoverable_bag() {
    require_private_netns();
    let bag = scratch("graph_sigkill").join("killed");
    let domain = fresh_domain();
    let sim = start_sim(domain);
    let recorder = record(domain, &bag, &[ODOM, "--chunk-size", "4096"]);
    std::thread::sleep(Duration::from_secs(6));
    let mut recorder = recorder;
    let child = recorder.child.as_mut().unwrap();
    child.kill().unwrap(); // SIGKILL
    let _ = child.wait();
    drop(sim);
    assert!(
        !bag.join("metadata.yaml").exists(),
        "a killed recorder writes no metadata"
    );

    let report = BagReader::open(&bag).unwrap().summarize().unwrap();
    assert!(
        report
            .problems
            .iter()
            .any(|p| matches!(p, Problem::Unfinished { .. })),
        "{:?}",
        report.problems
    );
    assert!(
        report.messages >= 20,
        "recovered only {} messages",
        report.messages
    );
    let recovered = odometry_in(&bag);
    for pair in recovered.windows(2) {
        assert!(pair[0].1.header.stamp <= pair[1].1.header.stamp, "in order");
    }
    let meta = reindex(&bag).unwrap();
    assert_eq!(meta.message_count, report.messages);
    let info = std::process::Command::new(INFO).arg(&bag).output().unwrap();
    assert!(info.status.success(), "{}", describe("bag_info", &info));
    eprintln!("recovered {} messages after SIGKILL", report.messages);
}
