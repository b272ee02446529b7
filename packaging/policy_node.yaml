# policy_node on a COLA2 vehicle (/etc/auv/policy_node.yaml; `policy_node --help` lists
# every parameter). The model comes from AUV_MODEL in vehicle.env.
/**/policy_node:
  ros__parameters:
    # NavSts in, cola2_msgs/Setpoints out (or body_velocity_req for COLA2's controller).
    interface: cola2
    output: cola2_setpoints
    # The safety layer (docs/architecture.md); 0 switches a rule off. Set them for the
    # dive site before the first dive.
    max_depth_m: 30.0
    min_altitude_m: 2.0
    max_slew_per_s: 2.0
    # Navigation or sensor data older than this means zero thrust, s.
    input_timeout_s: 0.5
