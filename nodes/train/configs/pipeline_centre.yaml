# A candidate (issue 27; docs/training.md, "The centre line as an input"): the
# CNN-LSTM fed, beside the 84x84 grey frame, the pipe's centre line that the reward's
# own extraction finds in each frame (centre_line_input; policy_node runs the same
# extraction, from the model's metadata). Fine-tuned from the shipped frame-only
# pipeline.onnx (its motion encoder widened with zero weights for the new inputs, so
# it starts as that model) on pipes of every look, with reward_node's default
# extraction, and episodes that end only after 6 s (60 frames) without a pipe so
# that it learns to find a pipe it lost:
#   ppo_train train --config nodes/train/configs/pipeline_centre.yaml \
#       --init nodes/policy/models/pipeline.onnx --out runs/pipeline_centre --no-eval
task: pipeline
scenario: ../../../scenarios/pipeline_looks.yaml
seed: 1
model_version: pipeline-centre-v1
navigation: ideal
ppo:
  envs: 8
  steps_per_env: 128
  total_steps: 500000
  epochs: 3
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
# As pipeline.yaml: surge and yaw through the surge pair, surge capped at 0.6.
action:
  names: [surge, yaw]
  thrusters: [[0.6, -1.0], [0.6, 1.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
centre_line_input: true
end_after_unseen_frames: 60
pipeline_reward:
  lost_penalty: 1.0
  lost_frames: 10
eval:
  episodes: 50
  seed: 1099511627776
