# Obstacle avoidance (paper section IV.B): three waypoints past a few rocks, sonar
# only. Depth is held by the vehicle's autopilot; the policy steers in the plane.
name: maze_simple
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 0.0]
  heading_rad: 0.0
  depth_m: 5.0
  position_jitter_m: 0.3
  heading_jitter_rad: 0.2
depth_hold:
  depth_m: 5.0
episode:
  timeout_s: 180.0
world:
  type: maze
  arrival_radius_m: 1.5
  waypoints_m: [[20.0, 0.0], [20.0, 20.0], [0.0, 20.0]]
  obstacles:
    - {type: circle, center_m: [10.0, 0.5], radius_m: 1.5}
    - {type: circle, center_m: [21.0, 10.0], radius_m: 2.0}
    - {type: polygon, points_m: [[8.0, 18.0], [12.0, 17.0], [11.0, 22.0], [9.0, 21.5]]}
    - {type: segment, a_m: [-5.0, -5.0], b_m: [25.0, -5.0]}
    - {type: segment, a_m: [25.0, -5.0], b_m: [25.0, 25.0]}
    - {type: segment, a_m: [25.0, 25.0], b_m: [-5.0, 25.0]}
    - {type: segment, a_m: [-5.0, 25.0], b_m: [-5.0, -5.0]}
