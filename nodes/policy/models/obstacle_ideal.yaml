# Stage 1 of the shipped obstacle policy (launch_scripts/train_obstacle.sh): PPO on the
# default maze with the paper's observation (5 sonar ranges, u v r, heading, one-hot
# waypoint) and shaped reward (eq. 5-6), on the exact state (navigation: ideal). This
# was the shipped model until navigation noise: 99 % held-out success on ideal
# navigation, 72 % on the vehicle's. Stage 2 (obstacle.yaml) fine-tunes it under noise.
# PPO from fresh weights under noise did not learn in 3-6 M steps (docs/training.md).
# Hyperparameters from the authors' code unless noted; docs/training.md says why each
# change was made and what it measured.
task: obstacle
scenario: ../../../scenarios/maze_simple.yaml
seed: 1
model_version: obstacle-maze_simple-v1
navigation: ideal
ppo:
  envs: 16
  steps_per_env: 256
  total_steps: 3000000
  epochs: 4
  minibatch: 64
  learning_rate: 3.0e-4        # authors: 1e-3 (collapsed repeatedly here)
  lr_decay: true
  adam_eps: 1.0e-5
  gamma: 0.995                  # authors: 0.99; waypoints are 200-400 steps apart
  gae_lambda: 0.95
  clip: 0.2
  value_coef: 0.5
  entropy_coef: 0.0             # authors: 0.01 (std grew without bound: clipping hides the noise)
  max_grad_norm: 0.5
  obs_clip: 5.0
network:
  hidden: 64
  init_log_std: -1.0
# Surge and yaw through the surge pair (port = surge - yaw, starboard = surge + yaw);
# the depth autopilot drives the heave pair; no sway.
action:
  names: [surge, yaw]
  thrusters: [[1.0, -1.0], [1.0, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
reward:
  collision_range_m: 0.3
  collision_penalty: 20.0
  alive_per_m: 0.002
  target_surge_m_s: 0.5
  surge_weight: 1.0
  sway_weight: 1.0
  yaw_rate_weight: 1.0
  arrival_bonus: 50.0
  impatience_per_step: 0.05
strategies:
  one_hot_target: true
  shaped_reward: true
eval:
  episodes: 100
  seed: 1099511627776
