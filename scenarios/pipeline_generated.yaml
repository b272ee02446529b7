# Pipeline following on a new pipe every episode (paper section IV-C, with the pipe
# drawn by the generator so a policy is trained and evaluated on pipes it has not
# seen): 220 m of straight runs and 15-60 degree bends, and a new look of the water,
# light, seabed and pipe each episode.
name: pipeline_generated
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 0.0]
  heading_rad: 0.0
  depth_m: 5.0
  position_jitter_m: 1.0
  heading_jitter_rad: 0.3
depth_hold:
  depth_m: 5.0
episode:
  timeout_s: 600.0
world:
  type: generated_pipeline
  seabed_depth_m: 8.0
  generator:
    length_m: 220.0
    straight_range_m: [10.0, 40.0]
    bend_range_deg: [15.0, 60.0]
    bend_radius_m: 10.0
    diameter_m: 0.5
    color_rgb: [0.8, 0.7, 0.2]
    burial_fraction: 0.3
appearance:
  randomize:
    turbidity_scale: [0.5, 2.0]
    light_scale: [0.6, 1.4]
    texture_scale: [0.5, 2.0]
    texture_contrast_scale: [0.5, 1.5]
    snow_density_scale: [0.0, 3.0]
    pipe_diameter_scale: [0.8, 1.2]
    attenuation_color_jitter: 0.2
    backscatter_color_jitter: 0.2
    color_cast_jitter: 0.1
    seabed_color_jitter: 0.2
    pipe_color_jitter: 0.3
