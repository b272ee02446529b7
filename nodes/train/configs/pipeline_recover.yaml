# A candidate, not the shipped model (issue 27; docs/training.md, "Finding the pipe
# again"): as pipeline_looks.yaml (the shipped pipeline.onnx fine-tuned on pipes of
# every look), but a training episode ends only after 6 s (60 frames) without a pipe
# instead of the reward's 1 s, so the policy learns to find a pipe it lost, as it
# must on a dive (the evaluation never ends an episode on a loss):
#   ppo_train train --config nodes/train/configs/pipeline_recover.yaml \
#       --init nodes/policy/models/pipeline.onnx --out runs/pipeline_recover --no-eval
task: pipeline
scenario: ../../../scenarios/pipeline_looks.yaml
seed: 3
model_version: pipeline-recover-v1
navigation: ideal
ppo:
  envs: 8
  steps_per_env: 128
  total_steps: 600000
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
end_after_unseen_frames: 60
pipeline_reward:
  lost_penalty: 1.0
  lost_frames: 10
eval:
  episodes: 50
  seed: 1099511627776
