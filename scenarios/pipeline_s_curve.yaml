# Pipeline following: an S-curve (y = 8 sin(2 pi x / 60) m), sampled every 2.5 m.
name: pipeline_s_curve
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 1.5]
  heading_rad: 0.7
  depth_m: 5.0
  position_jitter_m: 0.5
  heading_jitter_rad: 0.3
depth_hold:
  depth_m: 5.0
episode:
  timeout_s: 200.0
world:
  type: pipeline
  seabed_depth_m: 8.0
  pipe:
    diameter_m: 0.5
    color_rgb: [0.2, 0.2, 0.2]
    points_m:
      - [0.0, 0.0]
      - [2.5, 2.071]
      - [5.0, 4.0]
      - [7.5, 5.657]
      - [10.0, 6.928]
      - [12.5, 7.727]
      - [15.0, 8.0]
      - [17.5, 7.727]
      - [20.0, 6.928]
      - [22.5, 5.657]
      - [25.0, 4.0]
      - [27.5, 2.071]
      - [30.0, 0.0]
      - [32.5, -2.071]
      - [35.0, -4.0]
      - [37.5, -5.657]
      - [40.0, -6.928]
      - [42.5, -7.727]
      - [45.0, -8.0]
      - [47.5, -7.727]
      - [50.0, -6.928]
      - [52.5, -5.657]
      - [55.0, -4.0]
      - [57.5, -2.071]
      - [60.0, -0.0]
      - [62.5, 2.071]
      - [65.0, 4.0]
      - [67.5, 5.657]
      - [70.0, 6.928]
      - [72.5, 7.727]
      - [75.0, 8.0]
      - [77.5, 7.727]
      - [80.0, 6.928]
      - [82.5, 5.657]
      - [85.0, 4.0]
      - [87.5, 2.071]
      - [90.0, 0.0]
# Domain randomisation for training: each episode draws its own water, light, seabed
# and pipe look (seeded by the episode seed).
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
