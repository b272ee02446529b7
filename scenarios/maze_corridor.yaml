# Obstacle avoidance: an L-shaped corridor of walls 4 m wide, waypoints at the bend
# and at the far end.
name: maze_corridor
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 0.0]
  heading_rad: 0.0
  depth_m: 5.0
  position_jitter_m: 0.2
  heading_jitter_rad: 0.1
depth_hold:
  depth_m: 5.0
episode:
  timeout_s: 200.0
world:
  type: maze
  arrival_radius_m: 1.2
  waypoints_m: [[18.0, 0.0], [18.0, 18.0]]
  obstacles:
    - {type: segment, a_m: [-3.0, -2.0], b_m: [20.0, -2.0]}
    - {type: segment, a_m: [20.0, -2.0], b_m: [20.0, 22.0]}
    - {type: segment, a_m: [-3.0, 2.0], b_m: [16.0, 2.0]}
    - {type: segment, a_m: [16.0, 2.0], b_m: [16.0, 22.0]}
    - {type: segment, a_m: [-3.0, -2.0], b_m: [-3.0, 2.0]}
    - {type: circle, center_m: [9.0, 1.0], radius_m: 0.6}
    - {type: circle, center_m: [17.0, 10.0], radius_m: 0.6}
