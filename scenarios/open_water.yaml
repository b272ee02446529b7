# Open water: no obstacles, no current, no depth autopilot. The default world of
# `girona_sim --headless`, for checking the raw vehicle dynamics. (The single far
# waypoint only exists because an obstacle world needs one.)
name: open_water
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 0.0]
  heading_rad: 0.0
  depth_m: 10.0
episode:
  timeout_s: 3599.0
world:
  type: maze
  arrival_radius_m: 1.0
  waypoints_m: [[100000.0, 0.0]]
  obstacles: []
