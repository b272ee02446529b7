//! Running graphs of processes in tests: the network rule (only inside a private
//! network namespace with loopback alone), one DDS domain per test, the test venv's
//! Python, and children that are killed when the test ends, however it ends.

use std::path::PathBuf;
use std::process::{Child, Command, Output, Stdio};
use std::sync::atomic::{AtomicU16, Ordering};
use std::time::{Duration, Instant};

/// Fails unless this process is in a network namespace whose only interface is
/// loopback, as `launch_scripts/test.sh` sets up; DDS must never reach a real network.
pub fn require_private_netns() {
    // /proc/self/net is per network namespace (/sys/class/net is per mount namespace).
    let dev = std::fs::read_to_string("/proc/self/net/dev").unwrap_or_default();
    let interfaces: Vec<&str> = dev
        .lines()
        .skip(2)
        .filter_map(|l| l.split(':').next())
        .map(str::trim)
        .collect();
    assert!(
        interfaces == ["lo"],
        "DDS tests must run in a private network namespace with only loopback (found interfaces {interfaces:?}); \
         run them through launch_scripts/test.sh"
    );
}

/// The Python of the test venv (`$AUV_VENV`, created by launch_scripts/setup_venv.sh).
pub fn venv_python() -> PathBuf {
    let venv = std::env::var("AUV_VENV").unwrap_or_else(|_| {
        panic!("AUV_VENV is not set: run the tests through launch_scripts/test.sh, which creates the venv with rclpy")
    });
    let python = PathBuf::from(venv).join("bin/python");
    assert!(
        python.exists(),
        "{} is missing: rerun launch_scripts/setup_venv.sh",
        python.display()
    );
    python
}

/// The repository root (for scripts under tests/python).
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

/// A DDS domain id no other test of this process uses (tests run in parallel).
pub fn fresh_domain() -> u16 {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    let base = 100 + (std::process::id() % 40) as u16 * 3;
    (base + NEXT.fetch_add(1, Ordering::SeqCst)) % 230
}

/// A command with the environment of a test graph: domain, loopback-only discovery,
/// and the Fast DDS profile that gives rclpy receive buffers big enough for images.
pub fn ros_command(program: impl Into<PathBuf>, domain: u16) -> Command {
    let mut cmd = Command::new(program.into());
    cmd.env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env(
            "FASTRTPS_DEFAULT_PROFILES_FILE",
            repo_root().join("launch_scripts/fastdds_profile.xml"),
        )
        .env("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
        .stdin(Stdio::null());
    cmd
}

/// How long a child stopped by a [`Guard`] (dropped, or past its wait) has after SIGTERM
/// before SIGKILL: a launch script's trap stops the nodes it started on TERM, which a
/// SIGKILL would leave running after the test.
const TERM_GRACE: Duration = Duration::from_secs(5);

/// Sends the signal named `name` (INT, TERM, STOP, ...) to `pid`; whether it was delivered.
fn send(pid: u32, name: &str) -> bool {
    Command::new("kill")
        .arg(format!("-{name}"))
        .arg(pid.to_string())
        .status()
        .is_ok_and(|s| s.success())
}

/// SIGTERM, then SIGKILL past [`TERM_GRACE`]; the exit status.
fn stop(child: &mut Child) -> std::io::Result<std::process::ExitStatus> {
    if let Some(status) = child.try_wait()? {
        return Ok(status);
    }
    send(child.id(), "TERM");
    let start = Instant::now();
    while start.elapsed() < TERM_GRACE {
        if let Some(status) = child.try_wait()? {
            return Ok(status);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = child.kill();
    child.wait()
}

/// A child process stopped on drop (SIGTERM, then SIGKILL). Its stdout and stderr go
/// to files, not pipes, so a chatty child can never block on a full pipe while the
/// test waits for it.
pub struct Guard {
    pub child: Option<Child>,
    name: String,
    stdout: PathBuf,
    stderr: PathBuf,
}

fn log_path(name: &str, stream: &str) -> PathBuf {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    let slug: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    let n = NEXT.fetch_add(1, Ordering::SeqCst);
    std::env::temp_dir().join(format!(
        "auv_test_{}_{n}_{slug}.{stream}",
        std::process::id()
    ))
}

impl Guard {
    pub fn spawn(name: &str, cmd: &mut Command) -> Guard {
        let (stdout, stderr) = (log_path(name, "out"), log_path(name, "err"));
        let file = |p: &PathBuf| {
            std::fs::File::create(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        };
        let child = cmd
            .stdout(file(&stdout))
            .stderr(file(&stderr))
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {name}: {e}"));
        Guard {
            child: Some(child),
            name: name.to_owned(),
            stdout,
            stderr,
        }
    }

    fn collect(&self, status: std::process::ExitStatus) -> Output {
        let read = |p: &PathBuf| std::fs::read(p).unwrap_or_default();
        let out = Output {
            status,
            stdout: read(&self.stdout),
            stderr: read(&self.stderr),
        };
        let _ = std::fs::remove_file(&self.stdout);
        let _ = std::fs::remove_file(&self.stderr);
        out
    }

    /// Waits up to `timeout` for exit; stops it past that. Panics naming the process
    /// and showing its output when it timed out.
    pub fn wait(mut self, timeout: Duration) -> Output {
        let mut child = self.child.take().expect("child present until waited");
        let start = Instant::now();
        loop {
            if let Ok(Some(status)) = child.try_wait() {
                return self.collect(status);
            }
            if start.elapsed() > timeout {
                let out = stop(&mut child).map(|status| self.collect(status));
                let text = out.map(|o| describe(&self.name, &o)).unwrap_or_default();
                panic!("{} did not finish within {timeout:?}\n{text}", self.name);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// What the child has written to stderr so far (node logs go there).
    pub fn log(&self) -> String {
        String::from_utf8_lossy(&std::fs::read(&self.stderr).unwrap_or_default()).into_owned()
    }

    /// SIGKILL: no chance to clean up, as a crash or the OOM killer; its output.
    pub fn kill(mut self) -> Output {
        let mut child = self.child.take().expect("child present until waited");
        let _ = child.kill();
        let status = child.wait().expect("wait for a killed child");
        self.collect(status)
    }

    /// Sends the signal named `name` (INT, STOP, CONT, ...); whether it was delivered.
    pub fn signal(&self, name: &str) -> bool {
        self.child
            .as_ref()
            .is_some_and(|child| send(child.id(), name))
    }

    /// Sends SIGINT (the way Ctrl-C stops a node) and waits for the exit.
    pub fn interrupt(self, timeout: Duration) -> Output {
        self.signal("INT");
        self.wait(timeout)
    }
}

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(child) = &mut self.child {
            let _ = stop(child);
        }
        let _ = std::fs::remove_file(&self.stdout);
        let _ = std::fs::remove_file(&self.stderr);
    }
}

/// Output as text, with the process's name, for assertion messages.
pub fn describe(name: &str, out: &Output) -> String {
    format!(
        "{name} exited with {}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// A binary of another workspace crate, from the target dir beside the running test
/// executable (target/<profile>/). `cargo test --workspace` builds every crate's
/// binaries first; a single-crate run needs `cargo build -p CRATE --bin NAME`.
pub fn workspace_binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().unwrap_or_default();
    let dir = exe
        .parent()
        .and_then(std::path::Path::parent)
        .map(PathBuf::from)
        .unwrap_or_default();
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} missing: build it first (cargo test --workspace builds every binary)",
        path.display()
    );
    path
}

/// A workspace node in `domain` with these ROS parameters (`name:=value`).
pub fn spawn_node(name: &str, domain: u16, params: &[String]) -> Guard {
    let mut cmd = ros_command(workspace_binary(name), domain);
    cmd.arg("--ros-args");
    for p in params {
        cmd.args(["-p", p]);
    }
    Guard::spawn(name, &mut cmd)
}

/// bag_record keeping `topics` (full names) in `bag`.
pub fn record_topics(domain: u16, bag: &std::path::Path, topics: &[&str]) -> Guard {
    Guard::spawn(
        "bag_record",
        ros_command(workspace_binary("bag_record"), domain)
            .args(topics)
            .arg("-o")
            .arg(bag)
            .args(["--stats-period", "0"]),
    )
}

/// The last JSON line a successful child printed on stdout (its summary).
pub fn json_summary(name: &str, out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", describe(name, out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let line = stdout.lines().rev().find(|l| l.starts_with('{'));
    let line = line.unwrap_or_else(|| panic!("no JSON summary\n{}", describe(name, out)));
    serde_json::from_str(line).unwrap_or_else(|e| panic!("bad JSON {line}: {e}"))
}

/// A node in the test process itself on `domain` (namespace /girona500, loopback
/// discovery), for publishing inputs to and reading outputs of the nodes under test.
pub fn test_node(name: &'static str, domain: u16) -> auv_runtime::RosNode {
    use auv_runtime::{DiscoveryRange, NodeConfig, RosArgs, RosEnv, RosNode, Shutdown};
    let config = NodeConfig {
        name,
        namespace: "/girona500",
        params: vec![],
    };
    let env = RosEnv {
        domain_id: domain,
        range: DiscoveryRange::Localhost,
    };
    let args = RosArgs::parse(Vec::new()).expect("no arguments");
    RosNode::start(config, args, env, Shutdown::default()).expect("start the test node")
}

/// Polls `ok` every 20 ms inside `node`'s executor until it holds or `timeout`
/// passes; its last answer.
pub fn wait_for(
    node: &auv_runtime::RosNode,
    timeout: Duration,
    mut ok: impl FnMut() -> bool,
) -> bool {
    let start = Instant::now();
    node.run_until_stopped(async {
        while !ok() && start.elapsed() < timeout {
            smol::Timer::after(Duration::from_millis(20)).await;
        }
    });
    ok()
}

/// Calls the std_srvs/Trigger service `service` (a full name) from a test node on
/// `domain`, waiting up to 20 s for it to appear; its answer's message. Panics when
/// the call fails or the answer says it did not succeed.
pub fn call_trigger(domain: u16, service: &str) -> String {
    use auv_msgs::std_srvs::{Trigger, TriggerRequest};
    let mut node = test_node("trigger_caller", domain);
    let mut client = node.service_client::<Trigger>(service).unwrap();
    let n = &node;
    let answer = n
        .run_until_stopped(async {
            client.wait_for_service(n, Duration::from_secs(20)).await?;
            client
                .call(TriggerRequest::default(), Duration::from_secs(10))
                .await
        })
        .expect("the test node runs");
    match answer {
        Ok(a) if a.success => a.message,
        Ok(a) => panic!("{service} did not succeed: {}", a.message),
        Err(e) => panic!("{service}: {e}"),
    }
}
