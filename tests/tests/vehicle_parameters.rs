//! The vehicle-interface parameters that cannot work together are refused at start
//! with the reason and what to set instead (private network namespace: the nodes
//! join DDS before they read the rest of their parameters).

use auv_tests::harness::{describe, fresh_domain, repo_root, require_private_netns, spawn_node};
use std::time::Duration;

/// Starts `node` with `params`; asserts it exits non-zero saying `needle`.
fn refused(node: &str, params: &[String], needle: &str) {
    let out = spawn_node(node, fresh_domain(), params).wait(Duration::from_secs(30));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains(needle),
        "{node} {params:?}: expected a refusal saying {needle:?}\n{}",
        describe(node, &out)
    );
}

#[test]
fn interface_parameters_that_do_not_fit_are_refused_with_the_reason() {
    require_private_netns();
    let model = format!(
        "model:={}",
        repo_root()
            .join("nodes/policy/models/obstacle.onnx")
            .display()
    );
    refused(
        "policy_node",
        &[model.clone(), "output:=velocity".into()],
        "parameter `output` = \"velocity\": expected thrusters, cola2_setpoints or body_velocity_req",
    );
    refused(
        "policy_node",
        &[model, "max_depth_m:=30".into()],
        "need the depth and altitude of COLA2's navigation: set interface:=cola2",
    );
    refused(
        "girona_sim",
        &["command_input:=body_velocity".into()],
        "is COLA2's controller/body_velocity_req: set interface:=cola2 too",
    );
}
