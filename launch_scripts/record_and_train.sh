#!/usr/bin/env bash
# The record-and-train loop on the obstacle task: policy_node drives the graph with the
# deployed policy sampling its actions (stochastic mode) while bag_record records;
# ppo_train then trains on that bag (PPO against the recorded log-probabilities) plus
# in-process online rollouts, starting from the deployed model; the new model
# replaces the deployed file and policy_node hot-reloads it without restarting. Each
# round prints how the deployed policy did in the graph (from its bag) and how the
# model trained from it does on held-out seeds; a last round records the final model.
# Runs in a private network namespace with only loopback, in lockstep.
#
# usage: launch_scripts/record_and_train.sh [--rounds K] [--episodes E] [--start MODEL]
#            [--updates N] [--bags-only] [--seed S] [--eval-episodes N] [--out DIR]
#            [--config FILE] [--scenario FILE] [--interface I] [--domain ID]
#            [--params FILE]
#   --rounds K        record-and-train rounds (default 4)
#   --episodes E      episodes recorded per round (default 8)
#   --start MODEL     the policy to improve (default: a weak one, trained here on
#                     20480 env steps of the config: it collides before any waypoint)
#   --updates N       PPO iterations per round, each over the round's bag and a batch
#                     of online env steps (the config's envs x steps_per_env; default 20)
#   --bags-only       train on the recorded bags alone, no online rollouts (each round
#                     is then one bounded PPO step: return rises, success comes slowly)
#   --seed S          round k records episodes S + k*E ... (default 5000; training
#                     seeds stay below 2^40, held-out evaluation seeds start there)
#   --eval-episodes N held-out deterministic episodes per model (default 20)
#   --out DIR         models, bags, training runs and the summary (default
#                     runs/record_and_train; emptied first)
#   --config FILE     training config (default nodes/train/configs/obstacle_ideal.yaml;
#                     its rollouts fly the scenario's navigation, as the graph does)
#   --scenario FILE   the world to record and train in (default
#                     scenarios/maze_short.yaml, one rock before one waypoint, which
#                     three rounds learn to finish; the config's own, the default maze
#                     of three waypoints, takes about 1.5 M env steps to a first success)
#   --interface I     native (default): the nodes talk over dvl/twist, imu/data and
#                     thrusters/setpoints; cola2: over a Girona 500's COLA2 topics
#                     (navigator/navigation in, controller/thruster_setpoints out), so
#                     the bags are what a vehicle's recorder would keep
#   --domain ID       ROS_DOMAIN_ID (default 44)
#   --params FILE     node parameters (ROS 2 params-file YAML; default
#                     launch_scripts/params/obstacle_avoidance.yaml); the loop's own
#                     settings (model, stochastic mode, seeds, lockstep) win over it
set -euo pipefail
script=record_and_train.sh
source "$(dirname "$0")/graph_lib.sh"
cd "$graph_repo"
rounds=4
episodes=8
start_model=
updates=20
online=(--online)
seed=5000
eval_episodes=20
out=runs/record_and_train
config=nodes/train/configs/obstacle_ideal.yaml
scenario=scenarios/maze_short.yaml
interface=native
domain=44
params=launch_scripts/params/obstacle_avoidance.yaml
args=("$@")
while [[ $# -gt 0 ]]; do
    case "$1" in
        --rounds) rounds=$2; shift ;;
        --episodes) episodes=$2; shift ;;
        --start) start_model=$2; shift ;;
        --updates) updates=$2; shift ;;
        --bags-only) online=() ;;
        --seed) seed=$2; shift ;;
        --eval-episodes) eval_episodes=$2; shift ;;
        --out) out=$2; shift ;;
        --config) config=$2; shift ;;
        --scenario) scenario=$2; shift ;;
        --interface) interface=$2; shift ;;
        --domain) domain=$2; shift ;;
        --params) params=$2; shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
case "$interface" in
    native) output=thrusters ;;
    cola2) output=cola2_setpoints ;;
    *) echo "$script: --interface must be native or cola2, got $interface" >&2; exit 2 ;;
esac
for f in "$config" "$params" "$scenario" ${start_model:+"$start_model"}; do
    [[ -f $f ]] || { echo "$script: no such file: $f" >&2; exit 2; }
done
train_bin=$graph_bin/ppo_train
if [[ ${AUV_IN_NETNS:-} != 1 ]]; then
    graph_build
    if [[ -z ${AUV_BIN_DIR:-} ]]; then
        echo "$script: building ppo_train (release)..." >&2
        cargo build --release -q -p auv_train --bin ppo_train
    fi
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
scenario=$(realpath "$scenario")
graph_init
graph_fresh_out "$out" summary.txt
if [[ -z $start_model ]]; then
    echo "$script: training the weak starting policy (20480 env steps)..." >&2
    "$train_bin" train --config "$config" --scenario "$scenario" --navigation scenario \
        --total-steps 20480 --no-eval \
        --model-version round-0 --out "$out/start" > "$out/start.log" 2>&1 \
        || { tail -n 5 "$out/start.log" >&2; exit 1; }
    start_model=$out/start/model.onnx
fi
cp "$start_model" "$out/start.onnx"
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
out=$(realpath "$out")
config=$(realpath "$config")
params=$(realpath "$params")
deployed=$out/deployed.onnx
cp "$out/start.onnx" "$deployed"
summary=$out/summary.txt
: > "$summary"
graph_start policy_node policy_node --ros-args --params-file "$params" -p model:="$deployed" -p mode:=stochastic \
    -p interface:="$interface" -p output:="$output" \
    -p seed:="$seed" -p reload_check_s:=0.2 -p sync_wait_s:=2.0
echo "logs in $graph_logs; bags, models and runs in $out" >&2

# The held-out evaluation of a model: "success X%, collisions Y%, ... waypoints Z".
evaluate() {
    "$train_bin" eval "$1" --scenario "$scenario" --episodes "$eval_episodes" --config "$config" \
        | sed 's/.*episodes from seed [0-9]*: //'
}

# Records round $1's episodes with the deployed policy into $out/bags/round_$1.
record() {
    local k=$1 first=$((seed + $1 * episodes))
    graph_start sonar_publisher sonar_publisher --ros-args --params-file "$params" \
        -p scenario:="$scenario" -p seed:="$first"
    graph_start reward_node reward_node --ros-args --params-file "$params" -p mode:=obstacle \
        -p interface:="$interface" -p sync_wait_s:=2.0
    graph_start bag_record bag_record -a -o "$out/bags/round_$k" --compression zstd --stats-period 0 \
        --custom-data auv.seed="$first"
    sleep 1
    graph_start girona_sim girona_sim --ros-args --params-file "$params" \
        -p scenario:="$scenario" -p seed:="$first" \
        -p mode:=lockstep -p max_episodes:="$episodes" -p interface:="$interface"
    graph_wait girona_sim sonar_publisher reward_node bag_record policy_node
    sleep 0.2
    graph_stop bag_record
    graph_stop sonar_publisher
    graph_stop reward_node
}

# The graph's episodes of a round, from its bag: "success X%, ... mean return R ...".
in_graph() {
    "$train_bin" bags --init "$deployed" --bag "$out/bags/round_$1" 2>&1 \
        | sed -n 's/^bags: [0-9]* transitions, //p'
}

current="the start model"
for ((k = 0; k <= rounds; k++)); do
    record "$k"
    line="round $k, $current in the graph ($episodes stochastic episodes): $(in_graph "$k")"
    echo "$line" | tee -a "$summary"
    ((k < rounds)) || break
    next=round-$((k + 1))
    run=$out/train/$next
    "$train_bin" train --config "$config" --scenario "$scenario" --navigation scenario \
        --init "$deployed" --bag "$out/bags/round_$k" \
        --iterations "$updates" "${online[@]}" --model-version "$next" --no-eval --out "$run" \
        > "$out/train_$next.log" 2>&1 \
        || { echo "$script: training failed; its log ends with:" >&2; tail -n 5 "$out/train_$next.log" >&2; exit 1; }
    echo "  trained $next from it: held-out $(evaluate "$run/model.onnx")" | tee -a "$summary"
    # Replace the deployed file atomically; policy_node loads it beside the old one.
    cp "$run/model.onnx" "$deployed.tmp"
    mv -f "$deployed.tmp" "$deployed"
    for _ in $(seq 100); do
        grep -q "deployed.onnx@$next now in control" "$graph_logs/policy_node.log" && break
        graph_check policy_node
        sleep 0.1
    done
    grep -q "deployed.onnx@$next now in control" "$graph_logs/policy_node.log" \
        || { echo "$script: policy_node did not reload $next; its log ends with:" >&2; tail -n 5 "$graph_logs/policy_node.log" >&2; exit 1; }
    current=$next
done
echo "start model held-out: $(evaluate "$out/start.onnx")" | tee -a "$summary"
echo "final model held-out: $(evaluate "$deployed")" | tee -a "$summary"
