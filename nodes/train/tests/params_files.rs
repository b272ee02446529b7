//! The launch scripts' reward_node parameters pay the reward each shipped model was
//! trained on: a bag the demo records trains offline on the same reward, and the
//! progress lines report it.

use auv_reward::reward::obstacle::ObstacleRewardParams;
use auv_train::config::TrainConfig;
use serde_yaml_ng::Value;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The obstacle reward reward_node gets from these params files, in order (later
/// files win, as ROS 2 layers them), over the library's defaults.
fn reward_node_obstacle(files: &[&str]) -> ObstacleRewardParams {
    let mut tree = serde_yaml_ng::to_value(ObstacleRewardParams::default()).unwrap();
    for file in files {
        let text = std::fs::read_to_string(root().join(file)).unwrap();
        let doc: Value = serde_yaml_ng::from_str(&text).unwrap();
        let params = &doc["/girona500/reward_node"]["ros__parameters"];
        let Value::Mapping(params) = params else {
            panic!("{file}: no /girona500/reward_node parameters");
        };
        for (key, value) in params {
            if let Some(name) = key.as_str().and_then(|k| k.strip_prefix("obstacle.")) {
                tree[name] = value.clone();
            }
        }
    }
    serde_yaml_ng::from_value(tree).unwrap()
}

fn trained_on(model_config: &str) -> ObstacleRewardParams {
    TrainConfig::load(&root().join(model_config))
        .unwrap()
        .reward
}

#[test]
fn the_obstacle_demo_pays_the_shipped_models_reward() {
    let demo = ["launch_scripts/params/obstacle_avoidance.yaml"];
    assert_eq!(
        reward_node_obstacle(&demo),
        trained_on("nodes/policy/models/obstacle.yaml")
    );
    let beacon = [demo[0], "launch_scripts/params/obstacle_beacon.yaml"];
    let paid = reward_node_obstacle(&beacon);
    assert_eq!(paid, trained_on("nodes/policy/models/obstacle_beacon.yaml"));
    assert!(
        paid.approach_per_m > 0.0,
        "the beacon model's approach term"
    );
}
