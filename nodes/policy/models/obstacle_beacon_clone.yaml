task: obstacle
scenario: ../../../scenarios/maze_generated.yaml
seed: 1
model_version: obstacle_beacon-maze_generated-v3
ppo:
  envs: 32
  steps_per_env: 256
  total_steps: 2000000
  epochs: 4
  minibatch: 128
  learning_rate: 0.0003
  lr_decay: true
  adam_eps: 0.00001
  gamma: 0.995
  gae_lambda: 0.95
  clip: 0.2
  value_coef: 0.5
  entropy_coef: 0.0
  max_grad_norm: 0.5
  obs_clip: 5.0
  norm_adv: true
  norm_reward: true
  sequence: 8
network:
  hidden: 128
  init_log_std: -1.0
  lstm: 64
  recurrent: false
action:
  names:
  - surge
  - yaw
  thrusters:
  - - 1.0
    - -1.0
  - - 1.0
    - 1.0
  - - 0.0
    - 0.0
  - - 0.0
    - 0.0
  - - 0.0
    - 0.0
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
  proximity_range_m: 0.0
  proximity_weight: 0.0
pipeline_reward:
  lost_penalty: 1.0
  lost_frames: 10
strategies:
  one_hot_target: false
  shaped_reward: true
  beacon: true
  planner: true
eval:
  episodes: 100
  seed: 1099511627776
init: runs/obstacle_beacon/ppo/model.onnx
offline:
  bags: []
  iterations: 6
  online: false
  behaviour_cloning: true
  pilot_episodes: 150
