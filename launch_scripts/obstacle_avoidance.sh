#!/usr/bin/env bash
# The closed-loop obstacle-avoidance demo: girona_sim, sonar_publisher, reward_node
# (eq. 5-6) and policy_node running the shipped policy (nodes/policy/models/obstacle.onnx) through the default
# maze over DDS, in lockstep (each sim step waits for the setpoints stamped with its
# state), inside a private network namespace with only loopback. Prints every episode
# event as it happens, a progress line (sim time, return, waypoints, collisions) every
# few seconds, and a summary; exits non-zero if a node dies.
#
# usage: launch_scripts/obstacle_avoidance.sh [--episodes N] [--seed S]
#            [--scenario FILE] [--model FILE] [--stochastic] [--realtime] [--domain ID]
#            [--record DIR] [--loss PERCENT] [--params FILE] [--progress S] [--beacon]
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
#   --loss P       drop P % of the DDS data packets (samples, heartbeats, acknacks of
#                  every topic) in the private namespace with nftables, to see the graph
#                  on a lossy link; discovery traffic is spared (RTPS puts it on even
#                  ports, data on odd ones)
#   --params F     node parameters (ROS 2 params-file YAML; default
#                  launch_scripts/params/obstacle_avoidance.yaml); the options above win
#   --progress S   wall seconds between progress lines (default 2; 0: none)
#   --beacon       the beacon variant: beacon_publisher ranges the current waypoint's
#                  pinger for policy_node, and the defaults become a new generated
#                  maze every episode (scenarios/maze_generated.yaml) and
#                  nodes/policy/models/obstacle_beacon.onnx; reward_node pays that
#                  model's reward (launch_scripts/params/obstacle_beacon.yaml, layered
#                  over the params)
set -euo pipefail
script=obstacle_avoidance.sh
source "$(dirname "$0")/graph_lib.sh"
cd "$graph_repo"
episodes=3
seed=1099511627776
scenario=
model=
beacon=0
mode=lockstep
policy_mode=deterministic
domain=42
record=
loss=0
params=launch_scripts/params/obstacle_avoidance.yaml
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
        --loss) loss=$2; shift ;;
        --params) params=$2; shift ;;
        --progress) progress=$2; shift ;;
        --beacon) beacon=1 ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
if [[ $beacon == 1 ]]; then
    scenario=${scenario:-scenarios/maze_generated.yaml}
    model=${model:-nodes/policy/models/obstacle_beacon.onnx}
else
    scenario=${scenario:-scenarios/maze_simple.yaml}
    model=${model:-nodes/policy/models/obstacle.onnx}
fi
for f in "$scenario" "$model" "$params"; do
    [[ -f $f ]] || { echo "$script: no such file: $f" >&2; exit 2; }
done
if [[ ${AUV_IN_NETNS:-} != 1 ]]; then
    graph_build
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
graph_init
if [[ $loss != 0 ]]; then
    [[ $loss =~ ^[0-9]+$ && $loss -le 100 ]] || { echo "$script: --loss $loss: a whole percentage 0..100" >&2; exit 2; }
    command -v nft > /dev/null || { echo "$script: --loss needs nftables (apt-get install nftables)" >&2; exit 2; }
    nft add table inet auv_loss
    nft add chain inet auv_loss out '{ type filter hook output priority 0; policy accept; }'
    # Counted twice: every data packet, then the ones dropped (read back at the end).
    nft add rule inet auv_loss out udp dport and 1 == 1 counter
    nft add rule inet auv_loss out udp dport and 1 == 1 numgen random mod 100 "<" "$loss" counter drop
    echo "$script: dropping $loss % of the DDS data packets on loopback" >&2
fi
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
scenario=$(realpath "$scenario")
model=$(realpath "$model")
params=$(realpath "$params")
graph_start sonar_publisher sonar_publisher --ros-args --params-file "$params" \
    -p scenario:="$scenario" -p seed:="$seed"
sensors=(sonar_publisher)
reward=(-p mode:=obstacle)
if [[ $beacon == 1 ]]; then
    graph_start beacon_publisher beacon_publisher --ros-args --params-file "$params" \
        -p scenario:="$scenario" -p seed:="$seed"
    sensors+=(beacon_publisher)
    reward=(--params-file "$graph_repo/launch_scripts/params/obstacle_beacon.yaml" "${reward[@]}")
fi
graph_closed_loop "progress: .*" "${reward[@]}"
graph_closed_loop_wait "${sensors[@]}"
if [[ $loss != 0 ]]; then
    counts=($(nft list chain inet auv_loss out | grep -o 'packets [0-9]*' | cut -d' ' -f2))
    sent=${counts[0]:-0} dropped=${counts[1]:-0}
    echo "lossy link: nftables dropped $dropped of $sent DDS data packets ($(( sent > 0 ? 100 * dropped / sent : 0 )) %)"
fi
echo "summary: $episodes episode(s) in $(graph_loop_wall) s wall: $(graph_count Done) done (all waypoints), $(graph_count Collision) collisions, $(graph_count Timeout) timeouts; $(graph_count WaypointReached) waypoints reached"
