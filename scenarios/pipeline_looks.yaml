# Pipeline following on pipes of every look (issue 27): the generated pipes of
# pipeline_generated.yaml, each episode drawn from families of pipe coatings (with
# field joints, anodes, rope wrapping and marine growth), seabed types and lighting
# modes, with vignetting. What the camera policy trains on; the families in
# pipeline_looks_heldout.yaml are never drawn here.
name: pipeline_looks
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
      - name: concrete
        rgb: [0.50, 0.50, 0.47]
        weight: 2
        surface: {joints: {spacing_m: 12.2, width_m: 0.6, color_rgb: [0.26, 0.25, 0.23]}}
      - name: white
        rgb: [0.80, 0.80, 0.78]
      - name: black
        rgb: [0.05, 0.05, 0.05]
        weight: 2
        surface: {anodes: {spacing_m: 24.4, width_m: 0.3, color_rgb: [0.62, 0.62, 0.64]}}
      - name: yellow
        rgb: [0.80, 0.70, 0.20]
      - name: grown
        rgb: [0.45, 0.45, 0.42]
        surface: {growth: {coverage: 0.6, patch_m: 0.4, color_rgb: [0.20, 0.27, 0.10]}}
      - name: roped
        rgb: [0.08, 0.08, 0.08]
        weight: 0.5
        surface: {wrap: {pitch_m: 0.45, width_m: 0.06, color_rgb: [0.70, 0.60, 0.40]}}
    seabed_types:
      - name: sand
        seabed: {color_rgb: [0.55, 0.50, 0.40]}
      - name: rippled sand
        seabed: {color_rgb: [0.58, 0.53, 0.42], ripple_wavelength_m: 0.4, ripple_direction_deg: 20}
      - name: rippled sand across
        seabed: {color_rgb: [0.52, 0.48, 0.40], ripple_wavelength_m: 0.3, ripple_direction_deg: 100}
      - name: mud
        seabed: {color_rgb: [0.30, 0.28, 0.22], texture_scale_m: 1.0, texture_contrast: 0.15}
      - name: rocks
        seabed: {color_rgb: [0.45, 0.43, 0.40], texture_scale_m: 1.5, texture_contrast: 0.7}
    light_modes:
      - name: sun
        weight: 2
        light: {}
      - name: sun and lamps
        light: {lamp_intensity: 8.0, lamp_beam_deg: 35}
      - name: lamps at night
        backscatter_scale: 0.1
        light: {ambient_rgb: [0.01, 0.01, 0.01], surface_irradiance_rgb: [0.0, 0.0, 0.0], lamp_intensity: 20.0, lamp_beam_deg: 40}
      - name: overcast
        backscatter_scale: 0.5
        light: {ambient_rgb: [0.08, 0.09, 0.10], surface_irradiance_rgb: [0.4, 0.4, 0.4]}
