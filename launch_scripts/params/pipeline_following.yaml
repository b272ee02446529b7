# Node parameters of launch_scripts/pipeline_following.sh, in the ROS 2 params-file
# format every node of ours reads (--ros-args --params-file FILE). The script's own
# options (--scenario, --seed, --model, --stochastic, --realtime, --episodes,
# --debug-image) are passed as -p after this file and win over it; edit or copy this
# file (the script's --params FILE) for the rest. `<node> --help` lists each node's
# parameters.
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
    # The pipeline reward (paper eq. 7; docs/reward.md): a frame without a pipe is
    # worth -lost_penalty; lost_frames of them in a row are PIPELINE_LOST.
    pipeline.lost_penalty: 1.0
    pipeline.lost_frames: 10
    # A twist further than this from a frame's stamp is stale: no reward, s.
    twist_timeout_s: 0.5
