# Node parameters of launch_scripts/obstacle_avoidance.sh, in the ROS 2 params-file
# format every node of ours reads (--ros-args --params-file FILE). The script's own
# options (--scenario, --seed, --model, --stochastic, --realtime, --episodes) are
# passed as -p after this file and win over it; edit or copy this file (the script's
# --params FILE) for the rest. A name a node does not declare in its own section is
# an error at start, naming the node's parameters; `<node> --help` lists them.
/girona500/girona_sim:
  ros__parameters:
    # Realtime: sim seconds per wall second.
    rate_factor: 1.0
    # Realtime: setpoints older than this (sim time) mean zero thrust, s.
    setpoint_timeout_s: 0.2
    # Lockstep: wall time to wait for the stamped setpoints before warning, s.
    lockstep_timeout_s: 2.0
/girona500/policy_node:
  ros__parameters:
    # An input older than this (wall clock) means zero thrust, s.
    input_timeout_s: 0.5
    # Watchdog rate while inputs are stale, Hz.
    rate_hz: 10.0
    # How often the model file is checked for a hot reload, s.
    reload_check_s: 1.0
/girona500/reward_node:
  ros__parameters:
    # The obstacle reward (paper eq. 5-6; docs/reward.md).
    obstacle.collision_range_m: 0.3
    obstacle.collision_penalty: 20.0
    obstacle.arrival_bonus: 50.0
    obstacle.target_surge_m_s: 0.5
    # A twist further than this from a scan's stamp is stale: no reward, s.
    twist_timeout_s: 0.5
