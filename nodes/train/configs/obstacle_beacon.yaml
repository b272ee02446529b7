# The beacon variant (nodes/policy/models/obstacle_beacon.onnx), beyond the paper: the
# motion input carries the range and bearing to an acoustic beacon at the current
# waypoint instead of the one-hot code, and the onboard planner's heading error
# (strategies.planner: auv_policy::planner, the shortest path round the sonar echoes
# heard, to where the beacon's fixes put the waypoint; dead-reckoned, no position), so
# one policy works in mazes it never saw. It trains on a new generated maze every
# episode and is evaluated on held-out ones. Two stages
# (launch_scripts/train_obstacle.sh --beacon): PPO with this config (2 M steps: 56 %
# held-out success; its normalisation statistics and weights are the start), then
# behaviour cloning of 150 onboard-pilot demonstrations on training seeds
# (--init STAGE1 --pilot-episodes 150 --behaviour-cloning --iterations 6: 92 %).
# The reward is the paper's shaped reward plus an approach term (the beacon range
# closed, per metre), with a wider network (hidden 128) fed by 32 environments.
task: obstacle
scenario: ../../../scenarios/maze_generated.yaml
seed: 1
model_version: obstacle_beacon-maze_generated-v3
# Trained on the exact state, as shipped; retraining under noise is open (issue 28).
navigation: ideal
ppo:
  envs: 32
  steps_per_env: 256
  total_steps: 2000000
  epochs: 4
  minibatch: 128
  learning_rate: 3.0e-4
  lr_decay: true
  adam_eps: 1.0e-5
  gamma: 0.995
  gae_lambda: 0.95
  clip: 0.2
  value_coef: 0.5
  entropy_coef: 0.0
  max_grad_norm: 0.5
  obs_clip: 5.0
network:
  hidden: 128
  init_log_std: -1.0
action:
  names: [surge, yaw]
  thrusters: [[1.0, -1.0], [1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
# Every per-step cost adds up over the discount horizon (about 200 steps at gamma
# 0.995): with the default maze's weights, crashing (-20) was cheaper than living in a
# crowded maze, and the policy learnt to crash. The approach term gives the urge to
# move that impatience gave; the alive term is off, since it paid for hovering.
reward:
  collision_range_m: 0.3
  collision_penalty: 100.0
  alive_per_m: 0.0
  target_surge_m_s: 0.5
  surge_weight: 0.1
  sway_weight: 0.1
  yaw_rate_weight: 0.05
  arrival_bonus: 50.0
  impatience_per_step: 0.01
  approach_per_m: 2.0
strategies:
  one_hot_target: false
  shaped_reward: true
  beacon: true
  planner: true
eval:
  episodes: 100
  seed: 1099511627776
