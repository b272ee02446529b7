# Stage 3 of the shipped beacon variant (nodes/policy/models/obstacle_beacon.onnx;
# launch_scripts/train_obstacle.sh --beacon): the behaviour clone of stage 2 (its
# weights and normalisation are the start, --init) fine-tuned by online PPO on the
# vehicle's noisy navigation (the scenario's default) with the dynamics randomised per
# episode, at a third of stage 1's learning rate, the clone's action std started afresh
# at e^-1.6 (network.reset_log_std: the clone's was e^-5, and PPO clipped 98 % of the
# samples). The budget (2 M steps against 1 M) was chosen on validation seeds 2^39,
# 2^39 + 1000 and 2^39 + 2000 (docs/training.md); the held-out evaluation at 2^40 was
# run once, at the end. Stages 1 and 2: obstacle_beacon.yaml.
task: obstacle
scenario: ../../../scenarios/maze_generated.yaml
seed: 1
model_version: obstacle_beacon-maze_generated-v4
ppo:
  envs: 32
  steps_per_env: 256
  total_steps: 2000000
  epochs: 4
  minibatch: 128
  learning_rate: 1.0e-4        # stage 1: 3e-4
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
  init_log_std: -1.6
  reset_log_std: true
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
vehicle_randomization:
  added_mass_fraction: 0.2
  damping_fraction: 0.3
  thrust_fraction: 0.15
  time_constant_fraction: 0.3
eval:
  episodes: 100
  seed: 1099511627776
