//! The test harness's process guard: a test that ends early (a failed assertion, a
//! timeout) must not leave behind the nodes a launch script started.

use auv_tests::harness::Guard;
use std::process::Command;
use std::time::{Duration, Instant};

/// Whether `pid` is a live process (not gone, not a zombie waiting to be reaped).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|stat| {
            let state = stat
                .rsplit(')')
                .next()?
                .split_whitespace()
                .next()?
                .to_owned();
            Some(state != "Z")
        })
        .unwrap_or(false)
}

#[test]
fn a_dropped_guard_lets_a_script_stop_what_it_started() {
    // A script that, like graph_lib.sh's trap, stops its child on SIGTERM.
    let mut cmd = Command::new("bash");
    cmd.args([
        "-c",
        "sleep 300 & p=$!; trap 'kill $p; exit 143' TERM; echo $p >&2; wait",
    ]);
    let guard = Guard::spawn("script", &mut cmd);
    let start = Instant::now();
    let pid = loop {
        if let Ok(pid) = guard.log().trim().parse::<u32>() {
            break pid;
        }
        assert!(start.elapsed() < Duration::from_secs(10), "no pid printed");
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(alive(pid), "the script's child {pid} should be running");
    drop(guard);
    let start = Instant::now();
    while alive(pid) && start.elapsed() < Duration::from_secs(2) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let left = alive(pid);
    if left {
        let _ = Command::new("kill")
            .arg("-KILL")
            .arg(pid.to_string())
            .status();
    }
    assert!(!left, "the script's child {pid} outlived the dropped guard");
}
