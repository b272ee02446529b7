#!/usr/bin/env bash
# The vehicle-side nodes alone, against a graph that is already running (a Girona 500's
# COLA2, or the simulator): policy_node with the model, reward_node, and bag_record
# with --record. With --sim, girona_sim (standing in for COLA2's navigator and
# controller) and the model's sensor simulator run too, in a private network namespace
# with only loopback. Runs until Ctrl-C (or --duration); exits non-zero if a node dies.
#
# usage: launch_scripts/vehicle.sh --model FILE [--interface cola2|native] [--task T]
#            [--command setpoints|velocity] [--record DIR] [--sim] [--scenario FILE]
#            [--seed S] [--duration S] [--domain ID] [-p NAME:=VALUE]...
#   --model F      the policy (an ONNX file of nodes/policy/models or ppo_train)
#   --interface I  cola2 (default): navigation from navigator/navigation (NavSts),
#                  commands on controller/thruster_setpoints (cola2_msgs/Setpoints);
#                  native: dvl/twist + imu/data in, thrusters/setpoints out
#   --command C    cola2 only: setpoints (default; controller/thruster_setpoints) or
#                  velocity (controller/body_velocity_req: surge and yaw rate for
#                  COLA2's controller, or girona_sim's, to fly)
#   --task T       obstacle (default) or pipeline: reward_node's mode
#   --record DIR   record every topic into a rosbag2 MCAP bag at DIR (zstd chunks)
#   --sim          also girona_sim (interface as above, realtime) and sonar_publisher
#                  (obstacle) or camera_publisher (pipeline)
#   --scenario F   --sim's scenario (default scenarios/maze_simple.yaml, or
#                  scenarios/pipeline_generated.yaml for the pipeline task)
#   --seed S       --sim's episode seed (default 5000: a training seed, so a recorded
#                  bag can train offline)
#   --duration S   stop after S seconds (default: run until Ctrl-C)
#   --domain ID    ROS_DOMAIN_ID (default 42)
#   -p N:=V        a policy_node parameter, e.g. the safety layer's -p max_depth_m:=30
#                  -p min_altitude_m:=2 -p max_slew_per_s:=2 (README, "On a COLA2 graph")
set -euo pipefail
script=vehicle.sh
source "$(dirname "$0")/graph_lib.sh"
cd "$graph_repo"
model=
interface=cola2
command=setpoints
task=obstacle
record=
sim=0
scenario=
seed=5000
duration=0
domain=42
policy_params=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --model) model=$2; shift ;;
        --interface) interface=$2; shift ;;
        --command) command=$2; shift ;;
        --task) task=$2; shift ;;
        --record) record=$2; shift ;;
        --sim) sim=1 ;;
        --scenario) scenario=$2; shift ;;
        --seed) seed=$2; shift ;;
        --duration) duration=$2; shift ;;
        --domain) domain=$2; shift ;;
        -p) policy_params+=(-p "$2"); shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[[ -n $model ]] || { echo "$script: --model FILE is required (see --help)" >&2; exit 2; }
[[ -f $model ]] || { echo "$script: no model file $model" >&2; exit 2; }
sim_input=setpoints
case "$interface/$command" in
    cola2/setpoints) output=cola2_setpoints ;;
    cola2/velocity) output=body_velocity_req; sim_input=body_velocity ;;
    native/setpoints) output=thrusters ;;
    native/*) echo "$script: --command velocity needs --interface cola2" >&2; exit 2 ;;
    cola2/*) echo "$script: --command must be setpoints or velocity, got $command" >&2; exit 2 ;;
    *) echo "$script: --interface must be cola2 or native, got $interface" >&2; exit 2 ;;
esac
case "$task" in
    obstacle) sensor=sonar_publisher; scenario=${scenario:-scenarios/maze_simple.yaml} ;;
    pipeline) sensor=camera_publisher; scenario=${scenario:-scenarios/pipeline_generated.yaml} ;;
    *) echo "$script: --task must be obstacle or pipeline, got $task" >&2; exit 2 ;;
esac
if [[ $sim == 1 && -z ${AUV_IN_NETNS:-} ]]; then
    args=(--model "$model" --interface "$interface" --command "$command" --task "$task" --sim --scenario "$scenario"
          --seed "$seed" --duration "$duration" --domain "$domain" "${policy_params[@]}")
    [[ -n $record ]] && args+=(--record "$record")
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
export ROS_DOMAIN_ID=$domain
graph_build
graph_init
nodes=(policy_node reward_node)
graph_start policy_node policy_node --ros-args -p model:="$model" -p interface:="$interface" \
    -p output:="$output" "${policy_params[@]}"
graph_start reward_node reward_node --ros-args -p mode:="$task" -p interface:="$interface"
if [[ -n $record ]]; then
    custom=()
    [[ $sim == 1 ]] && custom=(--custom-data auv.seed="$seed")
    graph_start bag_record bag_record -a -o "$record" --compression zstd --stats-period 0 "${custom[@]}"
    nodes+=(bag_record)
fi
if [[ $sim == 1 ]]; then
    sleep 1
    graph_start "$sensor" "$sensor" --ros-args -p scenario:="$scenario" -p seed:="$seed"
    graph_start girona_sim girona_sim --ros-args -p scenario:="$scenario" -p seed:="$seed" \
        -p interface:="$interface" -p command_input:="$sim_input"
    nodes+=("$sensor" girona_sim)
fi
echo "$script: ${nodes[*]} running ($interface interface, $(basename "$model")); logs in $graph_logs" >&2
start=$(date +%s)
while (( duration == 0 || $(date +%s) - start < duration )); do
    graph_check "${nodes[@]}"
    sleep 0.5
done
for n in girona_sim "$sensor" policy_node reward_node bag_record; do
    graph_stop "$n"
done
if [[ -n $record ]]; then
    grep "^bag_record: " "$graph_logs/bag_record.log" | tail -n 1
fi
