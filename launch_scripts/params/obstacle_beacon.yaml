# Layered over obstacle_avoidance.yaml by `obstacle_avoidance.sh --beacon`: reward_node
# pays the beacon model's reward (the `reward:` section of
# nodes/policy/models/obstacle_beacon.yaml, approach term included; reward_node then
# reads beacon/relative), so a recorded bag carries the rewards training used.
# nodes/train/tests/params_files.rs checks the two agree.
/girona500/reward_node:
  ros__parameters:
    obstacle.collision_penalty: 100.0
    obstacle.alive_per_m: 0.0
    obstacle.surge_weight: 0.1
    obstacle.sway_weight: 0.1
    obstacle.yaw_rate_weight: 0.05
    obstacle.impatience_per_step: 0.01
    obstacle.approach_per_m: 2.0
