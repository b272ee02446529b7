# A candidate, not shipped: pipeline.yaml (the shipped pipeline policy) trained the
# same way but on the vehicle's noisy navigation (the scenario's default) with its
# dynamics randomised per episode. On validation seeds 2^39 and 2^39 + 1000 (50
# episodes each, noise and 20 % perturbed dynamics) it tied the shipped model (pipe in
# view 65.2 / 56.1 % against 60.6 / 65.4 %), so the shipped one stays
# (docs/training.md). Reproduce: ppo_train train --config THIS --out DIR --no-eval
task: pipeline
scenario: ../../../scenarios/pipeline_generated.yaml
seed: 1
model_version: pipeline-generated-noise-candidate
ppo:
  envs: 8
  steps_per_env: 128
  total_steps: 240000
  epochs: 3                     # authors: 4 (one epoch less is 25% more env steps in the time)
  minibatch: 64
  sequence: 8
  learning_rate: 3.0e-4
  lr_decay: true
  adam_eps: 1.0e-5
  gamma: 0.99
  gae_lambda: 0.95
  clip: 0.2
  value_coef: 0.5
  entropy_coef: 0.0
  max_grad_norm: 0.5
  obs_clip: 5.0
network:
  hidden: 64
  lstm: 64
  init_log_std: -1.0
# Surge and yaw through the surge pair (port = 0.6 surge - yaw, starboard = 0.6 surge
# + yaw), the surge capped at 0.6 of full thrust (about 1.1 m/s, an inspection speed):
# at full thrust (1.4 m/s) the camera's 1-3 m look-ahead left too little time for the
# bends and a third of the held-out pipes were lost at their first bend.
action:
  names: [surge, yaw]
  thrusters: [[0.6, -1.0], [0.6, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
vehicle_randomization:
  added_mass_fraction: 0.2
  damping_fraction: 0.3
  thrust_fraction: 0.15
  time_constant_fraction: 0.3
pipeline_reward:
  lost_penalty: 1.0
  lost_frames: 10
# The extraction this model trained with: the paper's chain (the blue channel's grey
# frame, Canny 15/45, the angle histogram), reward_node's default before issue 27.
# New models train with today's default (docs/reward.md).
extractor:
  colour_edges: false
  canny_low: 15.0
  canny_high: 45.0
  band: false
eval:
  episodes: 50
  seed: 1099511627776
