#!/usr/bin/env bash
# The closed-loop obstacle-avoidance demo: girona_sim, sonar_publisher, reward_node
# (eq. 5-6) and policy_node running the shipped policy (nodes/policy/models/obstacle.onnx) through the default
# maze over DDS, in lockstep (each sim step waits for the setpoints stamped with its
# state), inside a private network namespace with only loopback. Prints every episode
# event as it happens and a summary; exits non-zero if a node dies.
#
# usage: launch_scripts/obstacle_avoidance.sh [--episodes N] [--seed S]
#            [--scenario FILE] [--model FILE] [--stochastic] [--realtime] [--domain ID]
#            [--record DIR]
#   --episodes N   episodes to run (default 3)
#   --seed S       episode k is seeded S + k (default 2^40: seeds training never used)
#   --scenario F   scenario file (default scenarios/maze_simple.yaml)
#   --model F      policy model (default nodes/policy/models/obstacle.onnx)
#   --stochastic   sample actions from the policy (seeded by --seed), as training
#                  data needs, instead of taking its mean
#   --realtime     run at wall-clock speed instead of lockstep
#   --domain ID    ROS_DOMAIN_ID (default 42)
#   --record DIR   record every topic (sonar, twist, rewards, policy/step, ...) into a
#                  rosbag2 MCAP bag at DIR with bag_record (zstd chunks)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
episodes=3
seed=1099511627776
scenario=scenarios/maze_simple.yaml
model=nodes/policy/models/obstacle.onnx
mode=lockstep
policy_mode=deterministic
domain=42
record=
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
        -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "obstacle_avoidance.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
for f in "$scenario" "$model"; do
    [[ -f $f ]] || { echo "obstacle_avoidance.sh: no such file: $f" >&2; exit 2; }
done
if [[ ${AUV_IN_NETNS:-} != 1 ]]; then
    echo "building girona_sim, sonar_publisher, policy_node (release)..." >&2
    cargo build --release -q -p auv_sim -p auv_sensors -p auv_policy -p auv_reward -p auv_bag \
        --bin girona_sim --bin sonar_publisher --bin policy_node --bin reward_node --bin bag_record
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
bin=${CARGO_TARGET_DIR:-$repo/target}/release
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
logs=$(mktemp -d /tmp/obstacle_avoidance.XXXXXX)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    wait 2>/dev/null || true
}
trap cleanup EXIT
trap 'echo "interrupted" >&2; exit 130' INT TERM
scenario=$(realpath "$scenario")
model=$(realpath "$model")
"$bin/sonar_publisher" --ros-args -p scenario:="$scenario" -p seed:="$seed" \
    > "$logs/sonar_publisher.log" 2>&1 &
pids+=($!)
"$bin/policy_node" --ros-args -p model:="$model" -p mode:=$policy_mode -p seed:="$seed" > "$logs/policy_node.log" 2>&1 &
pids+=($!)
"$bin/reward_node" --ros-args -p mode:=obstacle > "$logs/reward_node.log" 2>&1 &
pids+=($!)
recorder=
if [[ -n $record ]]; then
    "$bin/bag_record" -a -o "$record" --compression zstd --stats-period 0 > "$logs/bag_record.log" 2>&1 &
    recorder=$!
fi
sleep 1
"$bin/girona_sim" --ros-args -p scenario:="$scenario" -p seed:="$seed" -p mode:="$mode" \
    -p max_episodes:="$episodes" > "$logs/girona_sim.log" 2>&1 &
sim=$!
pids+=($sim)
echo "running $episodes episode(s) of $(basename "$scenario") with $(basename "$model") ($policy_mode), $mode, logs in $logs" >&2
tail -n +1 -f "$logs/girona_sim.log" --pid "$sim" | grep --line-buffered -o "episode [0-9]* at .*" &
start=$(date +%s)
while kill -0 "$sim" 2>/dev/null; do
    names=(sonar_publisher policy_node reward_node)
    for i in 0 1 2; do
        name=${names[$i]}
        if ! kill -0 "${pids[$i]}" 2>/dev/null; then
            echo "obstacle_avoidance.sh: $name died; its log ($logs/$name.log) ends with:" >&2
            tail -n 5 "$logs/$name.log" >&2
            exit 1
        fi
    done
    sleep 0.5
done
if ! wait "$sim"; then
    echo "obstacle_avoidance.sh: girona_sim failed; its log ends with:" >&2
    tail -n 5 "$logs/girona_sim.log" >&2
    exit 1
fi
sleep 0.2
if [[ -n $recorder ]]; then
    kill -INT "$recorder" && wait "$recorder" || true
    tail -n 1 "$logs/bag_record.log"
fi
count() { grep -c ": $1 (" "$logs/girona_sim.log" || true; }
echo "summary: $episodes episode(s) in $(( $(date +%s) - start )) s wall: $(count Done) done (all waypoints), $(count Collision) collisions, $(count Timeout) timeouts; $(count WaypointReached) waypoints reached"
