//! bag_record and bag_play in DDS graphs (inside the private network namespace of
//! launch_scripts/netns.sh): girona_sim recorded, the bag checked, replayed into a
//! fresh graph where a subscriber gets the same messages in order with the original
//! relative timing (also with the sonar and camera nodes, images included); and a
//! recorder killed with SIGKILL leaves a recoverable bag; `--ordered` delivers across
//! topics in bag order.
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
    start_sim_on(domain, "maze_simple.yaml")
}

fn scenario_param(file: &str) -> String {
    format!(
        "scenario:={}",
        repo_root().join("scenarios").join(file).display()
    )
}

fn start_sim_on(domain: u16, scenario: &str) -> Guard {
    let mut cmd = ros_command(workspace_binary("girona_sim"), domain);
    cmd.arg("--ros-args")
        .args(["-p", "mode:=realtime"])
        .args(["-p", &scenario_param(scenario)]);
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
    let recorded = messages_in::<Odometry>(&bag, ODOM);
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
    let recovered = messages_in::<Odometry>(&bag, ODOM);
    for pair in recovered.windows(2) {
        assert!(pair[0].1.header.stamp <= pair[1].1.header.stamp, "in order");
    }
    let meta = reindex(&bag).unwrap();
    assert_eq!(meta.message_count, report.messages);
    let info = std::process::Command::new(INFO).arg(&bag).output().unwrap();
    assert!(info.status.success(), "{}", describe("bag_info", &info));
    eprintln!("recovered {} messages after SIGKILL", report.messages);
}

/// Every message of `topic` in a bag, decoded, with its log time.
fn messages_in<M: auv_msgs::RosMessage>(bag: &Path, topic: &str) -> Vec<(u64, M)> {
    let mut out = Vec::new();
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            if m.topic() == topic {
                out.push((m.log_time_ns, auv_msgs::decode::<M>(m.data).unwrap()));
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    out
}

#[test]
fn sensor_graph_round_trip() {
    use auv_msgs::sensor_msgs::{Image, LaserScan};
    require_private_netns();
    const SCAN: &str = "/girona500/sonar/scan";
    const IMAGE: &str = "/girona500/camera/image_raw";
    let bag = scratch("graph_sensors").join("sensors_bag");
    let domain = fresh_domain();
    // A pipe to look at (the sonar sees open water there: every beam at max range).
    let scenario = scenario_param("pipeline_straight.yaml");
    let sim = start_sim_on(domain, "pipeline_straight.yaml");
    let sensors: Vec<Guard> = ["sonar_publisher", "camera_publisher"]
        .iter()
        .map(|name| {
            let mut cmd = ros_command(workspace_binary(name), domain);
            cmd.args(["--ros-args", "-p", &scenario]);
            Guard::spawn(name, &mut cmd)
        })
        .collect();
    let recorder = record(domain, &bag, &[SCAN, IMAGE, "--compression", "lz4"]);
    std::thread::sleep(Duration::from_secs(6));
    let out = recorder.interrupt(Duration::from_secs(10));
    assert!(out.status.success(), "{}", describe("bag_record", &out));
    drop(sensors);
    drop(sim);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains(" 0 dropped, 0 receive errors)"), "{stderr}");
    let scans = messages_in::<LaserScan>(&bag, SCAN);
    let images = messages_in::<Image>(&bag, IMAGE);
    assert!(
        scans.len() >= 20 && images.len() >= 20,
        "{} scans, {} images",
        scans.len(),
        images.len()
    );

    // Replay into a fresh domain and receive both topics.
    let domain = fresh_domain();
    let mut node = test_node("replay_listener", domain);
    let scan_sub = node
        .subscriber::<LaserScan>(SCAN, qos::reliable(100))
        .unwrap();
    let image_sub = node.subscriber::<Image>(IMAGE, qos::reliable(100)).unwrap();
    let mut play = ros_command(PLAY, domain);
    play.arg(&bag).args(["--delay", "2"]);
    let player = Guard::spawn("bag_play", &mut play);
    let (mut got_scans, mut got_images) = (Vec::new(), Vec::new());
    wait_for(&node, Duration::from_secs(40), || {
        while let Ok(Some(m)) = scan_sub.try_recv() {
            got_scans.push((Instant::now(), m));
        }
        while let Ok(Some(m)) = image_sub.try_recv() {
            got_images.push((Instant::now(), m));
        }
        got_scans.len() >= scans.len() && got_images.len() >= images.len()
    });
    let out = player.wait(Duration::from_secs(20));
    assert!(out.status.success(), "{}", describe("bag_play", &out));
    assert_eq!(got_scans.len(), scans.len(), "every scan replayed");
    assert_eq!(got_images.len(), images.len(), "every image replayed");
    for (k, ((_, a), (_, b))) in got_scans.iter().zip(&scans).enumerate() {
        assert_eq!(a, b, "scan {k} differs or is out of order");
    }
    for (k, ((_, a), (_, b))) in got_images.iter().zip(&images).enumerate() {
        assert!(a == b, "image {k} differs or is out of order");
    }
    // Relative timing of the images follows the recorded log times.
    let (t0, r0) = (got_images[0].0, images[0].0);
    let worst = got_images
        .iter()
        .zip(&images)
        .map(|((t, _), (log, _))| {
            (t.duration_since(t0).as_secs_f64() - (log - r0) as f64 / 1e9).abs()
        })
        .fold(0.0, f64::max);
    assert!(worst < 0.1, "image replay timing off by up to {worst:.3} s");
    eprintln!(
        "replayed {} scans and {} images, worst image timing error {:.1} ms",
        got_scans.len(),
        got_images.len(),
        worst * 1e3
    );
}

/// nftables dropping `percent` % of the UDP packets sent to DDS domain `domain`'s
/// ports (7400 + 250 d and the 249 after it: its discovery and every participant's
/// data), so the graph tests beside it on other domains are untouched. Dropped with
/// the table; [`Loss::dropped`] reads its counter back.
struct Loss {
    table: String,
}

impl Loss {
    fn new(domain: u16, percent: u32) -> Loss {
        let table = format!("auv_order_{domain}");
        let first = 7400 + 250 * u32::from(domain);
        let ports = format!("{first}-{}", first + 249);
        let nft = |args: &[&str]| {
            let out = std::process::Command::new("nft").args(args).output();
            let out = out.expect("nft (nftables) is needed: launch_scripts/test.sh installs it");
            assert!(out.status.success(), "{}", describe("nft", &out));
        };
        nft(&["add", "table", "inet", &table]);
        let chain = "{ type filter hook output priority 0; policy accept; }";
        nft(&["add", "chain", "inet", &table, "out", chain]);
        let rule = format!("udp dport {ports} numgen random mod 100 < {percent} counter drop");
        nft(&["add", "rule", "inet", &table, "out", &rule]);
        Loss { table }
    }

    fn dropped(&self) -> u64 {
        let out = std::process::Command::new("nft")
            .args(["list", "table", "inet", &self.table])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        let packets = text
            .split("packets ")
            .nth(1)
            .and_then(|t| t.split(' ').next());
        packets
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no counter in {text}"))
    }
}

impl Drop for Loss {
    fn drop(&mut self) {
        let _ = std::process::Command::new("nft")
            .args(["delete", "table", "inet", &self.table])
            .output();
    }
}

/// The number of odometry messages of `bag_play` (`--ordered` or not) on a bag of
/// (event k, odometry k) pairs, logged 1 µs apart, that reached a subscriber before
/// their event could be taken, with 5 % of the domain's packets dropped (a lost event
/// is resent after its odometry went through): a node reading events when its
/// odometry arrives (as policy_node and reward_node do with their scans) would apply
/// that event a step late. Ordered, every message must arrive, in order; unordered, a
/// message can be lost for good (one lost at the end, or pushed out of the writer's
/// history before it was resent).
fn events_taken_late(ordered: bool, pairs: u32) -> usize {
    use auv_bag::{BagWriter, TopicSpec, WriterOptions};
    use auv_msgs::{RosMessage, auv::EpisodeEvent};
    const EVENTS: &str = "/girona500/episode/events";
    let bag = scratch(&format!("ordered_{ordered}")).join("pairs");
    let mut writer = BagWriter::create(&bag, WriterOptions::default()).unwrap();
    let events = writer
        .add_topic(TopicSpec::known(EVENTS, EpisodeEvent::TYPE_NAME))
        .unwrap();
    let odometry = writer
        .add_topic(TopicSpec::known(ODOM, Odometry::TYPE_NAME))
        .unwrap();
    for k in 0..pairs {
        let t = 1_000_000_000 + u64::from(k) * 2_000_000;
        let event = EpisodeEvent {
            waypoint_index: k,
            ..Default::default()
        };
        let mut odom = Odometry::default();
        odom.pose.pose.position.x = f64::from(k);
        let event = auv_msgs::encode(&event).unwrap();
        writer.write(events, t, t, &event).unwrap();
        let odom = auv_msgs::encode(&odom).unwrap();
        writer.write(odometry, t + 1_000, t, &odom).unwrap();
    }
    writer.finish().unwrap();

    let domain = fresh_domain();
    let loss = Loss::new(domain, 5);
    let mut node = test_node("order_listener", domain);
    let event_sub = node
        .subscriber::<EpisodeEvent>(EVENTS, qos::reliable(1000))
        .unwrap();
    let odom_sub = node
        .subscriber::<Odometry>(ODOM, qos::reliable(1000))
        .unwrap();
    let mut play = ros_command(PLAY, domain);
    play.arg(&bag).args(["--delay", "2"]);
    if ordered {
        play.arg("--ordered");
    }
    let player = Guard::spawn("bag_play", &mut play);
    // The indices of the events and odometry messages in arrival order, and the
    // odometry messages that came before their event could be taken.
    let (mut events, mut odoms, mut late) = (Vec::new(), Vec::new(), 0);
    let deadline = Instant::now() + Duration::from_secs(90);
    let mut last_arrival = Instant::now();
    smol::block_on(async {
        while odoms.last() != Some(&(pairs - 1)) && Instant::now() < deadline {
            let Some(m) = odom_sub
                .recv_timeout(Duration::from_millis(500))
                .await
                .unwrap()
            else {
                // Unordered, a message lost at the end may never be resent.
                if !odoms.is_empty() && last_arrival.elapsed() > Duration::from_secs(3) {
                    break;
                }
                continue;
            };
            last_arrival = Instant::now();
            while let Some(e) = event_sub.try_recv().unwrap() {
                events.push(e.waypoint_index);
            }
            let k = m.pose.pose.position.x as u32;
            if !events.contains(&k) {
                late += 1;
            }
            odoms.push(k);
        }
    });
    let out = player.wait(Duration::from_secs(30));
    assert!(out.status.success(), "{}", describe("bag_play", &out));
    if ordered {
        // Every message, each topic in order: nothing was lost for good.
        let all: Vec<u32> = (0..pairs).collect();
        assert_eq!(odoms, all, "odometry messages received");
        assert_eq!(events, all, "events received");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(", 0 not acknowledged in time)"), "{stderr}");
    }
    let dropped = loss.dropped();
    assert!(dropped > 0, "nftables dropped no packet");
    eprintln!(
        "ordered {ordered}: {late} of {pairs} odometry messages before their event, {dropped} packets dropped"
    );
    late
}

#[test]
fn ordered_playback_delivers_every_message_after_the_ones_logged_before_it() {
    require_private_netns();
    let late = events_taken_late(false, 150);
    assert!(
        late > 0,
        "without --ordered, no odometry overtook its event: no hazard shown"
    );
    let late = events_taken_late(true, 150);
    assert_eq!(
        late, 0,
        "with --ordered, odometry messages that overtook their event"
    );
}
