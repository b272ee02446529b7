# Obstacle avoidance: a rock field crossed by an old pipeline, four waypoints.
name: maze_rocks
vehicle: ../vehicles/girona500.yaml
start:
  position_m: [0.0, 0.0]
  heading_rad: 0.785
  depth_m: 5.0
  position_jitter_m: 0.3
  heading_jitter_rad: 0.2
depth_hold:
  depth_m: 5.0
current:
  mean_m_s: [0.1, 0.0, 0.0]
  random_walk_m_s_per_sqrt_s: 0.01
  bound_m_s: 0.05
episode:
  timeout_s: 300.0
world:
  type: maze
  arrival_radius_m: 1.5
  waypoints_m: [[15.0, 15.0], [30.0, 5.0], [40.0, 25.0], [20.0, 35.0]]
  obstacles:
    - {type: circle, center_m: [7.0, 8.0], radius_m: 1.2}
    - {type: circle, center_m: [22.0, 11.0], radius_m: 1.8}
    - {type: circle, center_m: [35.0, 14.0], radius_m: 1.0}
    - {type: circle, center_m: [31.0, 30.0], radius_m: 2.2}
    - {type: polygon, points_m: [[12.0, 3.0], [15.0, 2.0], [16.0, 5.0], [13.0, 6.0]]}
    - {type: polygon, points_m: [[26.0, 18.0], [29.0, 17.5], [30.0, 21.0], [27.5, 23.0], [25.5, 21.0]]}
    - {type: polygon, points_m: [[38.0, 4.0], [41.0, 6.0], [39.0, 9.0]]}
    # An old pipeline lying across the field, with a gap to pass through.
    - {type: segment, a_m: [-5.0, 20.0], b_m: [14.0, 20.0]}
    - {type: segment, a_m: [18.0, 20.0], b_m: [24.0, 20.0]}
