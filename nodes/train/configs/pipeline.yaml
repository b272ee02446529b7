# The shipped pipeline policy (nodes/policy/models/pipeline.onnx): recurrent PPO of
# the paper's CNN-LSTM (Fig. 7) on a new generated pipe and water every episode, from
# the camera alone (84x84 grey frame) plus u v r and the heading, with the reward of
# eq. 7 extracted from the image by blur, Canny, Hough and the angle histogram.
task: pipeline
scenario: ../../../scenarios/pipeline_generated.yaml
seed: 1
model_version: pipeline-generated-v1
# Trained on the exact state. Trained on noisy navigation with randomised dynamics
# instead (pipeline_noise.yaml), it tied this on validation seeds, so this stays.
navigation: ideal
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
