//! The closed loop on a lossy link: launch_scripts/obstacle_avoidance.sh in its own
//! private network namespace with nftables dropping 20 % of the DDS data packets
//! (samples, heartbeats and acknowledgements of every topic; discovery is spared), in
//! lockstep, against the same run without loss. Every topic of the loop is reliable, so the lossy run
//! must be the same run, only slower: every odometry message of the lossless run, bit
//! for bit, and every decision; nftables' counters show that about a fifth of the
//! data packets were dropped.

use auv_bag::BagReader;
use auv_msgs::RosMessage;
use auv_msgs::auv::PolicyStep;
use auv_msgs::builtin_interfaces::Time;
use auv_msgs::cdr;
use auv_msgs::nav_msgs::Odometry;
use auv_msgs::sensor_msgs::LaserScan;
use auv_tests::harness::{
    Guard, describe, fresh_domain, repo_root, require_private_netns, workspace_binary,
};
use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Odometry and decisions recorded in a bag, in stamp order.
fn recorded(bag: &Path) -> (Vec<Odometry>, Vec<PolicyStep>) {
    let (mut odometry, mut steps) = (Vec::new(), Vec::new());
    BagReader::open(bag)
        .unwrap()
        .read(|m| {
            match m.type_name() {
                Odometry::TYPE_NAME => odometry.push(cdr::decode::<Odometry>(m.data).unwrap()),
                PolicyStep::TYPE_NAME => steps.push(cdr::decode::<PolicyStep>(m.data).unwrap()),
                _ => {}
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    odometry.sort_by_key(|o| o.header.stamp);
    steps.sort_by_key(|s| s.header.stamp);
    (odometry, steps)
}

/// One 6 s episode (60 control steps) of the shipped policy with the script's
/// `options` (--loss P, --realtime) and `env`: the wall time, the number of messages
/// the recorder says it missed and the script's output.
fn run(
    scenario: &Path,
    options: &[&str],
    env: &[(&str, &str)],
    bag: &Path,
) -> (Duration, u64, String) {
    let bin_dir: PathBuf = workspace_binary("girona_sim").parent().unwrap().to_owned();
    let mut cmd = Command::new(repo_root().join("launch_scripts/obstacle_avoidance.sh"));
    cmd.env("AUV_BIN_DIR", bin_dir)
        .envs(env.iter().copied())
        .args(["--episodes", "1"])
        .args(options)
        .arg("--domain")
        .arg(fresh_domain().to_string())
        .arg("--scenario")
        .arg(scenario)
        .arg("--record")
        .arg(bag);
    let start = Instant::now();
    let out = Guard::spawn("obstacle_avoidance.sh", &mut cmd).wait(Duration::from_secs(300));
    assert!(
        out.status.success(),
        "{}",
        describe("obstacle_avoidance.sh", &out)
    );
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    // bag_record's last line: "... (N messages in F files, D dropped, E receive errors)".
    let dropped = stdout
        .split(" dropped")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no dropped count in {stdout}"));
    (start.elapsed(), dropped, stdout)
}

/// maze_simple with a 6 s time limit, in `dir`.
fn short_scenario(dir: &Path) -> PathBuf {
    let root = repo_root();
    let text = std::fs::read_to_string(root.join("scenarios/maze_simple.yaml")).unwrap();
    let vehicles = root.join("vehicles").display().to_string();
    let short = text
        .replace("../vehicles", &vehicles)
        .replace("timeout_s: 180.0", "timeout_s: 6.0");
    assert_ne!(short, text);
    let scenario = dir.join("short.yaml");
    std::fs::write(&scenario, short).unwrap();
    scenario
}

fn scratch(name: &str) -> PathBuf {
    let tmp = std::env::temp_dir().join(format!("auv_{name}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).unwrap();
    tmp
}

/// "lossy link: nftables dropped D of S DDS data packets" in the script's output: (D, S).
fn nft_counts(out: &str) -> (u64, u64) {
    let line = out
        .lines()
        .find_map(|l| l.strip_prefix("lossy link: nftables dropped "))
        .unwrap_or_else(|| panic!("no nftables counters in {out}"));
    let words: Vec<&str> = line.split(' ').collect();
    match (words.first(), words.get(1), words.get(2)) {
        (Some(d), Some(&"of"), Some(s)) => (d.parse().unwrap(), s.parse().unwrap()),
        _ => panic!("unreadable nftables counters: {line}"),
    }
}

#[test]
fn twenty_percent_packet_loss_gives_the_same_lockstep_run() {
    require_private_netns();
    let tmp = scratch("lossy");
    let scenario = short_scenario(&tmp);
    let (clean_time, clean_dropped, clean_out) = run(&scenario, &[], &[], &tmp.join("clean"));
    let (lossy_time, lossy_dropped, lossy_out) =
        run(&scenario, &["--loss", "20"], &[], &tmp.join("lossy"));
    for out in [&clean_out, &lossy_out] {
        assert!(out.contains("1 timeouts"), "{out}");
    }
    assert_eq!(clean_dropped, 0);
    assert!(!clean_out.contains("lossy link:"), "{clean_out}");
    // The loss happened: nftables' own counters, read back by the script.
    let (packets_dropped, packets_sent) = nft_counts(&lossy_out);
    let share = packets_dropped as f64 / packets_sent as f64;
    assert!(
        packets_sent > 1000 && (0.15..0.25).contains(&share),
        "nftables dropped {packets_dropped} of {packets_sent} data packets"
    );
    let (clean, clean_steps) = recorded(&tmp.join("clean"));
    let (lossy, lossy_steps) = recorded(&tmp.join("lossy"));
    eprintln!(
        "6 s episode in lockstep: {:.1} s wall without loss, {:.1} s with 20 % loss; \
         {packets_dropped} of {packets_sent} data packets dropped; odometry messages \
         recorded {} and {}, decisions {} and {}; the recorder reports {lossy_dropped} \
         messages missed under loss",
        clean_time.as_secs_f64(),
        lossy_time.as_secs_f64(),
        clean.len(),
        lossy.len(),
        clean_steps.len(),
        lossy_steps.len()
    );
    assert!(clean.len() >= 60, "{} odometry messages", clean.len());
    // The recorder subscribes to each topic once it discovers it, so the first
    // messages of a run may come before it does; from 0.5 s on, every message of the
    // clean run must be in the lossy one, equal.
    let settled = |t: Time| t.to_nanos() >= 500_000_000;
    let by_stamp = |v: &[Odometry]| -> BTreeMap<Time, Odometry> {
        v.iter().map(|o| (o.header.stamp, o.clone())).collect()
    };
    let lossy_odometry = by_stamp(&lossy);
    for o in clean.iter().filter(|o| settled(o.header.stamp)) {
        let got = lossy_odometry.get(&o.header.stamp);
        assert!(
            got.is_some(),
            "no odometry at {:?} in the lossy run",
            o.header.stamp
        );
        assert_eq!(
            got.unwrap().pose.pose,
            o.pose.pose,
            "the lossy run differs at {:?}",
            o.header.stamp
        );
    }
    // The recorder is a reliable subscriber too: what it misses (a sample the
    // publisher's history of 10 no longer holds when the repair is asked for) it must
    // say it missed. The decision on the final state answers nothing (the simulator
    // has exited) and may still be in flight when the recorder stops.
    let end = clean.last().unwrap().header.stamp;
    let lossy_decisions: BTreeMap<Time, &PolicyStep> =
        lossy_steps.iter().map(|s| (s.header.stamp, s)).collect();
    let mut unrecorded = 0;
    for s in clean_steps
        .iter()
        .filter(|s| settled(s.header.stamp) && s.header.stamp < end)
    {
        match lossy_decisions.get(&s.header.stamp) {
            Some(got) => assert_eq!((&got.observation, &got.action), (&s.observation, &s.action)),
            None => unrecorded += 1,
        }
    }
    assert!(
        unrecorded as u64 <= lossy_dropped,
        "{unrecorded} decisions missing from the lossy bag, {lossy_dropped} reported missed"
    );
    std::fs::remove_dir_all(&tmp).unwrap();
}

/// Sensor messages held back 0-150 ms at random by the runtime's test hook
/// (AUV_TEST_RECV_DELAY), so at 10 Hz many overtake one another, in a realtime run:
/// policy_node never decides on an observation older than one it already decided on
/// (its decisions, in the order it published them, are stamped ever later), it still
/// decides on most scans, the loop runs to the episode's end, and bag_record (delayed
/// alike) counts no message missed.
#[test]
fn delayed_and_reordered_sensor_messages_never_make_the_policy_decide_on_older_ones() {
    require_private_netns();
    let tmp = scratch("delayed");
    let scenario = short_scenario(&tmp);
    let bag = tmp.join("bag");
    let delay = (
        auv_runtime::recv_delay::ENV,
        "0-150:sonar/scan,dvl/twist,imu/data",
    );
    let (time, dropped, out) = run(&scenario, &["--realtime"], &[delay], &bag);
    assert!(out.contains("1 episode(s)"), "{out}");
    // The recorder's topics are reliable: what arrived out of order arrived.
    assert_eq!(dropped, 0, "{out}");
    let (mut scans, mut decided) = (0, Vec::new());
    BagReader::open(&bag)
        .unwrap()
        .read(|m| {
            match m.type_name() {
                LaserScan::TYPE_NAME => scans += 1,
                PolicyStep::TYPE_NAME => {
                    decided.push(cdr::decode::<PolicyStep>(m.data).unwrap().header.stamp)
                }
                _ => {}
            }
            ControlFlow::Continue(())
        })
        .unwrap();
    eprintln!(
        "6 s realtime episode, sensor messages held 0-150 ms: {scans} scans recorded, \
         {} decisions, {:.1} s wall",
        decided.len(),
        time.as_secs_f64()
    );
    for pair in decided.windows(2) {
        assert!(
            pair[0] < pair[1],
            "a decision on {:?} was published after one on {:?}",
            pair[1],
            pair[0]
        );
    }
    assert!(scans >= 50, "{scans} scans in a 6 s episode at 10 Hz");
    assert!(
        decided.len() * 2 >= scans,
        "{} decisions for {scans} scans",
        decided.len()
    );
    std::fs::remove_dir_all(&tmp).unwrap();
}
