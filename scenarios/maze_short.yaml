# A short run past one rock to a single waypoint, walled in: small enough that online
# PPO goes from crashing to arriving in about 250k env steps (40 s here), so the
# record-and-train loop can show success rising within a test's budget.
name: maze_short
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
  timeout_s: 60.0
world:
  type: maze
  arrival_radius_m: 1.5
  waypoints_m: [[14.0, 0.0]]
  obstacles:
    - {type: circle, center_m: [7.0, 0.3], radius_m: 1.5}
    - {type: segment, a_m: [-4.0, -6.0], b_m: [18.0, -6.0]}
    - {type: segment, a_m: [18.0, -6.0], b_m: [18.0, 6.0]}
    - {type: segment, a_m: [18.0, 6.0], b_m: [-4.0, 6.0]}
    - {type: segment, a_m: [-4.0, 6.0], b_m: [-4.0, -6.0]}
