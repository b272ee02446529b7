# The held-out appearance family for the camera policy (issue 27): the geometry,
# water and camera of pipeline_looks.yaml, with a pipe coating, a seabed type and a
# lighting mode that training never draws (a rusty pipe with patchy growth,
# seagrass, a narrow spotlight at dusk). Only evaluations use it.
name: pipeline_looks_heldout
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
    bend_range_deg: [15.0, 70.0]
    bend_radius_m: 10.0
    # A third of the bends are corners (pipeline_bend's kind), the rest 10 m arcs.
    corner_fraction: 0.3
    diameter_m: 0.5
    color_rgb: [0.8, 0.7, 0.2]
    burial_fraction: 0.3
appearance:
  vignetting: 0.3
  randomize:
    turbidity_scale: [0.5, 2.0]
    light_scale: [0.6, 1.4]
    texture_scale: [0.5, 2.0]
    texture_contrast_scale: [0.5, 1.5]
    snow_density_scale: [0.0, 3.0]
    pipe_diameter_scale: [0.8, 1.2]
    vignetting_scale: [0.0, 2.0]
    attenuation_color_jitter: 0.2
    backscatter_color_jitter: 0.2
    color_cast_jitter: 0.1
    seabed_color_jitter: 0.2
    pipe_color_jitter: 0.15
    pipe_colors:
      - name: rust
        rgb: [0.42, 0.20, 0.08]
        surface: {growth: {coverage: 0.3, patch_m: 0.3, color_rgb: [0.30, 0.25, 0.18]}}
    seabed_types:
      - name: seagrass
        seabed: {color_rgb: [0.16, 0.24, 0.10], texture_scale_m: 0.3, texture_contrast: 0.6}
    light_modes:
      - name: spotlight at dusk
        backscatter_scale: 0.3
        light: {ambient_rgb: [0.03, 0.035, 0.04], surface_irradiance_rgb: [0.15, 0.17, 0.18], lamp_intensity: 25.0, lamp_beam_deg: 22}
