# The shipped obstacle policy (nodes/policy/models/obstacle.onnx), stage 2 of
# launch_scripts/train_obstacle.sh: stage 1 (obstacle_ideal.yaml, the paper's PPO on
# the exact state; its weights and observation normalisation are the start, --init)
# fine-tuned on the default maze with the vehicle's navigation noise (the scenario's
# default) and the vehicle's dynamics randomised per episode, at a third of stage 1's
# learning rate. Both the budget (2 M steps against 1 M) and the randomisation (without
# it the fine-tune collapsed to 0 % by 1 M steps) were chosen on validation seeds
# 2^39, 2^39 + 1000 and 2^39 + 2000 (docs/training.md); the held-out evaluation at
# 2^40 was run once, at the end.
task: obstacle
scenario: ../../../scenarios/maze_simple.yaml
seed: 1
model_version: obstacle-maze_simple-v2
ppo:
  envs: 16
  steps_per_env: 256
  total_steps: 2000000
  epochs: 4
  minibatch: 64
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
  hidden: 64
  init_log_std: -1.0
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
vehicle_randomization:
  added_mass_fraction: 0.2
  damping_fraction: 0.3
  thrust_fraction: 0.15
  time_constant_fraction: 0.3
eval:
  episodes: 100
  seed: 1099511627776
