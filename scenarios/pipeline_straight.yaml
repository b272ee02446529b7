# Pipeline following (paper section IV.C): a straight pipe on a flat seabed, the
# vehicle starting beside it at 3 m altitude. Depth is held by the vehicle's autopilot;
# the policy steers with the surge pair.
name: pipeline_straight
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 1.0]     # 1 m north of the pipe's first point
  heading_rad: 0.0           # facing east, along the pipe
  depth_m: 5.0
  position_jitter_m: 0.5
  heading_jitter_rad: 0.3
depth_hold:
  depth_m: 5.0
episode:
  timeout_s: 120.0
world:
  type: pipeline
  seabed_depth_m: 8.0
  pipe:
    points_m: [[0.0, 0.0], [80.0, 0.0]]
    diameter_m: 0.6
    color_rgb: [0.85, 0.55, 0.1]
