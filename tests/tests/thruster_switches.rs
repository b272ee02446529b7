//! The two thruster switches of a COLA2 graph over DDS (private network namespace):
//! girona_sim (interface:=cola2, real time, standing in for COLA2's controller),
//! sonar_publisher and policy_node with the shipped obstacle model on COLA2's topics.
//! policy_node's own ~/disable_thrusters (its safety layer's switch) holds its
//! setpoints at zero until ~/enable_thrusters; the controller's
//! controller/disable_thrusters zeroes the thrust in the simulator whatever the
//! policy commands, until controller/enable_thrusters.

use auv_msgs::cola2_msgs::Setpoints;
use auv_runtime::{RosNode, Subscriber, qos};
use auv_tests::harness::{
    Guard, call_trigger, fresh_domain, repo_root, require_private_netns, spawn_node, test_node,
    wait_for,
};
use std::cell::Cell;
use std::time::{Duration, Instant};

/// The test's view of controller/thruster_setpoints.
struct Probe {
    node: RosNode,
    setpoints: Subscriber<Setpoints>,
}

impl Probe {
    /// Waits up to `timeout` until every setpoint received in the last `hold` is zero
    /// (`zero`) or the latest one is not; the time it took.
    fn until(&self, zero: bool, hold: Duration, timeout: Duration) -> Option<Duration> {
        let start = Instant::now();
        let since = Cell::new(None::<Instant>);
        let ok = wait_for(&self.node, timeout, || {
            while let Ok(Some(m)) = self.setpoints.try_recv() {
                let is_zero = m.setpoints.iter().all(|v| *v == 0.0);
                match (is_zero == zero, since.get()) {
                    (true, None) => since.set(Some(Instant::now())),
                    (false, _) => since.set(None),
                    (true, Some(_)) => {}
                }
            }
            since.get().is_some_and(|t| t.elapsed() >= hold)
        });
        ok.then(|| start.elapsed() - hold)
    }
}

/// How often `text` is in `guard`'s log so far.
fn count(guard: &Guard, text: &str) -> usize {
    guard.log().matches(text).count()
}

/// Whether `text` is in `guard`'s log more than `before` times within 2 s.
fn logged(guard: &Guard, text: &str, before: usize) -> bool {
    let start = Instant::now();
    while count(guard, text) <= before {
        if start.elapsed() > Duration::from_secs(2) {
            return false;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    true
}

#[test]
fn both_thruster_switches_stop_the_thrust_until_enabled_again() {
    require_private_netns();
    let root = repo_root();
    let domain = fresh_domain();
    let world = [
        format!(
            "scenario:={}",
            root.join("scenarios/maze_simple.yaml").display()
        ),
        "seed:=1099511627776".to_owned(),
    ];
    let cola2 = "interface:=cola2".to_owned();
    let mut node = test_node("switch_probe", domain);
    let probe = Probe {
        setpoints: node
            .subscriber("controller/thruster_setpoints", qos::reliable(50))
            .unwrap(),
        node,
    };
    let _sonar = spawn_node("sonar_publisher", domain, &world);
    let model = root.join("nodes/policy/models/obstacle.onnx");
    let policy = spawn_node(
        "policy_node",
        domain,
        &[
            format!("model:={}", model.display()),
            cola2.clone(),
            "output:=cola2_setpoints".into(),
        ],
    );
    let mut sim_params = world.to_vec();
    sim_params.extend(["mode:=realtime".into(), cola2]);
    let sim = spawn_node("girona_sim", domain, &sim_params);
    let long = Duration::from_secs(20);
    let (short, hold) = (Duration::from_secs(3), Duration::from_millis(500));
    assert!(
        probe.until(false, Duration::ZERO, long).is_some(),
        "the policy never took control:\n{}",
        policy.log()
    );

    // policy_node's switch: zero from its next decision (one control period, 0.1 s).
    let answer = call_trigger(domain, "/girona500/policy_node/disable_thrusters");
    assert_eq!(
        answer,
        "thrusters disabled: zero thrust until ~/enable_thrusters"
    );
    let zeroed = probe.until(true, hold, short);
    assert!(
        zeroed.is_some_and(|d| d < Duration::from_millis(500)),
        "setpoints not held at zero ({zeroed:?}):\n{}",
        policy.log()
    );
    let cut = "zero thrust: thrusters disabled (~/disable_thrusters) until ~/enable_thrusters";
    assert!(logged(&policy, cut, 0), "{}", policy.log());
    let answer = call_trigger(domain, "/girona500/policy_node/enable_thrusters");
    assert_eq!(
        answer,
        "thrusters enabled: the policy is in control from its next decision"
    );
    let back = probe.until(false, Duration::ZERO, short);
    assert!(
        back.is_some(),
        "the policy did not resume:\n{}",
        policy.log()
    );

    // The controller's switch: girona_sim flies zero thrust while the policy goes on.
    let said = "thrusters disabled: zero thrust until enable_thrusters";
    let before = count(&sim, said);
    let answer = call_trigger(domain, "/girona500/controller/disable_thrusters");
    assert_eq!(answer, said);
    assert!(logged(&sim, said, before), "{}", sim.log());
    assert!(
        probe.until(false, hold, short).is_some(),
        "the policy kept commanding"
    );
    let before = count(&sim, "thrusters enabled");
    let answer = call_trigger(domain, "/girona500/controller/enable_thrusters");
    assert_eq!(answer, "thrusters enabled");
    assert!(logged(&sim, "thrusters enabled", before), "{}", sim.log());
    eprintln!(
        "policy_node's switch: zero setpoints {} ms after the call",
        zeroed.unwrap().as_millis()
    );
}
