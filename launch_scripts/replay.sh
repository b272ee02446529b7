#!/usr/bin/env bash
# Replay: a recorded bag's sensor streams drive reward_node and policy_node again, with
# no simulator: bag_play publishes the bag's sonar/scan (or camera/image_raw), dvl/twist,
# imu/data and episode/events with /clock from bag time, in bag order across topics
# (--ordered: each message acknowledged before the next); the nodes reward and decide
# afresh with the model and parameters given; bag_record keeps what they publish; and
# each episode's recorded return is printed beside the replayed one, with a report PNG
# of both (bag_report). For trying a new model or new reward weights on data a vehicle
# recorded. Runs in a private network namespace with only loopback, at bag speed x R.
# With --in-process, bag_replay feeds the same inputs at their recorded arrival times
# through the nodes' own cores (auv_policy::core, auv_reward::core) with no DDS, as fast
# as they compute, and the same table and reports follow.
#
# usage: launch_scripts/replay.sh BAG [--model F] [--rate R] [--out DIR] [--params F]
#            [--domain ID] [--in-process]
#   BAG           a bag of the graph (bag_record -a, or obstacle_avoidance.sh --record)
#   --model F     policy model (default nodes/policy/models/obstacle.onnx for a sonar
#                 bag, nodes/policy/models/pipeline.onnx for a camera bag)
#   --rate R      playback speed factor (default 1)
#   --out DIR     the replayed bag and the reports (default runs/replay; emptied first)
#   --params F    node parameters (ROS 2 params-file YAML; default
#                 launch_scripts/params/obstacle_avoidance.yaml)
#   --domain ID   ROS_DOMAIN_ID (default 47)
#   --in-process  no DDS graph: bag_replay through the cores (--rate, --domain unused)
set -euo pipefail
script=replay.sh
source "$(dirname "$0")/graph_lib.sh"
cd "$graph_repo"
bag=
model=
rate=1
out=runs/replay
params=launch_scripts/params/obstacle_avoidance.yaml
domain=47
in_process=
args=("$@")
while [[ $# -gt 0 ]]; do
    case "$1" in
        --model) model=$2; shift ;;
        --rate) rate=$2; shift ;;
        --out) out=$2; shift ;;
        --params) params=$2; shift ;;
        --domain) domain=$2; shift ;;
        --in-process) in_process=1 ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        -*) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
        *) [[ -z $bag ]] || { echo "$script: one bag only ($bag, $1)" >&2; exit 2; }; bag=$1 ;;
    esac
    shift
done
[[ -n $bag ]] || { echo "$script: name the bag to replay (see --help)" >&2; exit 2; }
[[ -e $bag ]] || { echo "$script: no such bag: $bag" >&2; exit 2; }
[[ -f $params ]] || { echo "$script: no such file: $params" >&2; exit 2; }
# The task of the bag ($task, its sensor topic $primary) and the model to replay it with.
pick_task() {
    topics=$("$graph_bin/bag_info" "$bag" | grep -o "Topic: [^ ]*" | sed 's/Topic: //')
    has() { grep -qx "$1" <<< "$topics"; }
    ns=/girona500
    if has $ns/sonar/scan; then
        task=obstacle primary=$ns/sonar/scan
        model=${model:-nodes/policy/models/obstacle.onnx}
    elif has $ns/camera/image_raw; then
        task=pipeline primary=$ns/camera/image_raw
        model=${model:-nodes/policy/models/pipeline.onnx}
    else
        echo "$script: $bag has neither $ns/sonar/scan nor $ns/camera/image_raw to replay" >&2
        exit 2
    fi
    [[ -f $model ]] || { echo "$script: no such file: $model" >&2; exit 2; }
}

# Each episode's recorded and replayed bag_report lines, in $out/summary.txt.
summarise() {
    episodes=$("$graph_bin/bag_report" "$bag" -o "$out/recorded.png" | sed -n 's/.*episodes in bag: \[\([^]]*\)\].*/\1/p' | tr -d ',')
    {
        for k in ${episodes:-first}; do
            episode=(); [[ $k == first ]] || episode=(--episode "$k")
            for which in recorded replayed; do
                from=$bag; [[ $which == recorded ]] || from=$out/bag
                line=$("$graph_bin/bag_report" "$from" -o "$out/${which}_$k.png" "${episode[@]}" 2>&1 | tail -n 1)
                echo "$which $line"
            done
        done
    } | tee "$out/summary.txt"
    rm -f "$out/recorded.png"
}

if [[ -n $in_process ]]; then
    if [[ -z ${AUV_BIN_DIR:-} ]]; then
        echo "$script: building bag_replay, bag_report, bag_info (release)..." >&2
        cargo build --release -q -p auv_train -p auv_bag -p auv_report --bin bag_replay \
            --bin bag_report --bin bag_info
    fi
    pick_task
    graph_fresh_out "$out" summary.txt
    out=$(realpath "$out")
    "$graph_bin/bag_replay" "$bag" --model "$model" --out "$out/bag" --params "$params"
    summarise
    echo "reports in $out (recorded_K.png, replayed_K.png), the replayed bag in $out/bag"
    exit 0
fi
if [[ ${AUV_IN_NETNS:-} != 1 ]]; then
    graph_build
    if [[ -z ${AUV_BIN_DIR:-} ]]; then
        echo "$script: building bag_play, bag_report (release)..." >&2
        cargo build --release -q -p auv_bag -p auv_report --bin bag_play --bin bag_report
    fi
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
graph_init
pick_task
inputs=("$primary")
for t in $ns/dvl/twist $ns/imu/data $ns/episode/events; do
    if has "$t"; then inputs+=("$t"); else echo "$script: $bag has no $t; the nodes will say what they miss" >&2; fi
done
graph_fresh_out "$out" summary.txt
out=$(realpath "$out")
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
params=$(realpath "$params")
model=$(realpath "$model")
graph_start bag_record bag_record $ns/reward $ns/policy/step $ns/thrusters/setpoints \
    $ns/hough/center_line $ns/episode/events -o "$out/bag" --stats-period 0
graph_start policy_node policy_node --ros-args --params-file "$params" -p model:="$model" \
    -p use_sim_time:=true
graph_start reward_node reward_node --ros-args --params-file "$params" -p mode:=$task \
    -p use_sim_time:=true -p progress_period_s:=2
sleep 1
graph_start bag_play bag_play "$bag" --topics "${inputs[@]}" --clock 100 --rate "$rate" --delay 2 \
    --ordered
echo "replaying ${inputs[*]} of $bag ($task) through $(basename "$model") at x$rate, logs in $graph_logs" >&2
tail -n +1 -f "$graph_logs/reward_node.log" --pid "${graph_pids[bag_play]}" \
    | grep --line-buffered -o "progress: .*" &
graph_wait bag_play policy_node reward_node bag_record
sleep 1
graph_stop policy_node
graph_stop reward_node
graph_stop bag_record
grep "^bag_play: published" "$graph_logs/bag_play.log" | tail -n 1
grep "^bag_record: wrote" "$graph_logs/bag_record.log" | tail -n 1
summarise
echo "reports in $out (recorded_K.png, replayed_K.png), the replayed bag in $out/bag"
