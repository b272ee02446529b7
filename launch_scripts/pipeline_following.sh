#!/usr/bin/env bash
# The closed-loop pipeline-following demo: girona_sim, camera_publisher, reward_node
# (the Hough centre line and eq. 7) and policy_node running the shipped CNN-LSTM
# (nodes/policy/models/pipeline.onnx) along a pipe over DDS, in lockstep (each sim step
# waits for the setpoints stamped with its state), inside a private network namespace
# with only loopback. Prints every episode event as it happens, a progress line (sim
# time, return, heading error of the detected centre line, pipe in view) every few
# seconds, and a summary; exits non-zero if a node dies.
#
# usage: launch_scripts/pipeline_following.sh [--episodes N] [--seed S]
#            [--scenario FILE] [--model FILE] [--stochastic] [--realtime] [--domain ID]
#            [--record DIR] [--debug-image] [--params FILE] [--progress S]
#   --episodes N   episodes to run (default 1)
#   --seed S       episode k is seeded S + k (default 2^40 + 1, seeds training never
#                  used; the held-out evaluation's first, 2^40, starts off the pipe and
#                  takes 400 s to find it again: pipeline_eval.json's failure mode)
#   --scenario F   scenario file (default scenarios/pipeline_generated.yaml: a new
#                  220 m pipe with bends for every episode, from its seed)
#   --model F      policy model (default nodes/policy/models/pipeline.onnx)
#   --stochastic   sample actions from the policy (seeded by --seed) instead of taking
#                  its mean
#   --realtime     run at wall-clock speed instead of lockstep
#   --domain ID    ROS_DOMAIN_ID (default 43)
#   --record DIR   record every topic (camera frames included) into a rosbag2 MCAP bag
#                  at DIR with bag_record (zstd chunks)
#   --debug-image  reward_node also publishes hough/debug_image (edges, lines, centre)
#   --params F     node parameters (ROS 2 params-file YAML; default
#                  launch_scripts/params/pipeline_following.yaml); the options above win
#   --progress S   wall seconds between progress lines (default 2; 0: none)
set -euo pipefail
script=pipeline_following.sh
source "$(dirname "$0")/graph_lib.sh"
cd "$graph_repo"
episodes=1
seed=1099511627777
scenario=scenarios/pipeline_generated.yaml
model=nodes/policy/models/pipeline.onnx
mode=lockstep
policy_mode=deterministic
domain=43
record=
debug=false
params=launch_scripts/params/pipeline_following.yaml
progress=2
args=("$@")
while [[ $# -gt 0 ]]; do
    case "$1" in
        --episodes) episodes=$2; shift ;;
        --seed) seed=$2; shift ;;
        --scenario) scenario=$2; shift ;;
        --model) model=$2; shift ;;
        --stochastic) policy_mode=stochastic ;;
        --realtime) mode=realtime ;;
        --domain) domain=$2; shift ;;
        --record) record=$2; shift ;;
        --debug-image) debug=true ;;
        --params) params=$2; shift ;;
        --progress) progress=$2; shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
for f in "$scenario" "$model" "$params"; do
    [[ -f $f ]] || { echo "$script: no such file: $f" >&2; exit 2; }
done
if [[ ${AUV_IN_NETNS:-} != 1 ]]; then
    graph_build
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
graph_init
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
scenario=$(realpath "$scenario")
model=$(realpath "$model")
params=$(realpath "$params")
graph_start camera_publisher camera_publisher --ros-args --params-file "$params" \
    -p scenario:="$scenario" -p seed:="$seed"
graph_closed_loop "progress: .*|pipeline lost .*" -p mode:=pipeline -p debug_image:=$debug
graph_closed_loop_wait camera_publisher
lost=$(grep -c "pipeline lost at" "$graph_logs/reward_node.log" || true)
echo "summary: $episodes episode(s) in $(graph_loop_wall) s wall: $(graph_count Done) done (past the pipe's end), $(graph_count Timeout) timeouts, $(graph_count Collision) seabed collisions; pipeline lost $lost time(s)"
