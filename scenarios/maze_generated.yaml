# Obstacle avoidance for training: a new seeded maze every episode (rocks, pipes and
# boundary walls; every straight leg between waypoints blocked, a route always
# exists). The start pose comes from the generator.
name: maze_generated
vehicle: ../vehicles/girona500.yaml
start:
  depth_m: 5.0
  heading_jitter_rad: 0.0
depth_hold:
  depth_m: 5.0
current:
  mean_m_s: [0.0, 0.0, 0.0]
  random_walk_m_s_per_sqrt_s: 0.01
  bound_m_s: 0.1
episode:
  timeout_s: 300.0
world:
  type: generated_maze
  arrival_radius_m: 1.5
  generator:
    width_m: 60.0
    height_m: 60.0
    obstacle_count_range: [15, 30]
    waypoint_count: 3
    waypoint_spacing_min_m: 20.0
    clearance_m: 4.0
