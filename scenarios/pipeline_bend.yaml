# Pipeline following: a pipe with one 60 degree bend, half buried.
name: pipeline_bend
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, -1.0]
  heading_rad: 0.0
  depth_m: 5.0
  position_jitter_m: 0.5
  heading_jitter_rad: 0.3
depth_hold:
  depth_m: 5.0
episode:
  timeout_s: 150.0
world:
  type: pipeline
  seabed_depth_m: 8.0
  pipe:
    points_m: [[0.0, 0.0], [30.0, 0.0], [55.0, 43.3]]
    diameter_m: 0.5
    color_rgb: [0.8, 0.7, 0.2]
    burial_fraction: 0.5
