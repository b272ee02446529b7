#!/usr/bin/env bash
# Replay throughput in one run: the same bag through launch_scripts/replay.sh over DDS
# (bag_play at bag speed x R, policy_node, reward_node, bag_record in a private
# network namespace) and --in-process (bag_replay: the nodes' cores, no DDS), both with
# the bag's own settings. Prints decisions per second of each and their ratio, twice:
# for the whole script (start-up, replay, reports) and for the replay alone (the DDS
# one as bag_play's time from its first message to its last, with the nodes started
# and their model loaded: the bag's span over R until the graph cannot keep up; the
# in-process one as bag_replay times itself: reading the bag, deciding, rewarding,
# writing, without loading the model), and checks that both replays published the
# same summary. bag_play plays --ordered, so the DDS replay reproduces the run at any
# R; past about x20 on this 2-core machine it runs as fast as the graph goes.
#
# usage: launch_scripts/bench_replay.sh [BAG] [--rate R] [--params F]
#   BAG         default bags/obstacle_stochastic
#   --rate R    the DDS replay's playback speed factor (default 1)
#   --params F  node parameters (default launch_scripts/params/obstacle_avoidance.yaml)
# Builds in release mode.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
bag=bags/obstacle_stochastic
rate=1
params=launch_scripts/params/obstacle_avoidance.yaml
while [[ $# -gt 0 ]]; do
    case "$1" in
        --rate) rate=$2; shift ;;
        --params) params=$2; shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        -*) echo "bench_replay.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
        *) bag=$1 ;;
    esac
    shift
done
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$repo/target}
echo "bench_replay.sh: building (release)..." >&2
cargo build --release -q -p auv_sim -p auv_sensors -p auv_policy -p auv_reward -p auv_bag \
    -p auv_report -p auv_train --bin policy_node --bin reward_node --bin bag_record \
    --bin bag_play --bin bag_info --bin bag_report --bin bag_replay
export AUV_BIN_DIR=$CARGO_TARGET_DIR/release
out=$(mktemp -d /tmp/bench_replay.XXXXXX)
trap 'rm -rf "$out"' EXIT
seconds() { date +%s.%N; }

t0=$(seconds)
launch_scripts/replay.sh "$bag" --params "$params" --rate "$rate" --out "$out/dds" >"$out/dds.log" 2>&1 \
    || { tail -n 20 "$out/dds.log"; exit 1; }
t1=$(seconds)
launch_scripts/replay.sh "$bag" --params "$params" --in-process --out "$out/in_process" \
    >"$out/in_process.log" 2>&1 || { tail -n 20 "$out/in_process.log"; exit 1; }
t2=$(seconds)

cmp -s "$out/dds/summary.txt" "$out/in_process/summary.txt" \
    || { echo "bench_replay.sh: the replays differ:"; diff "$out/dds/summary.txt" "$out/in_process/summary.txt"; exit 1; }
decisions=$("$AUV_BIN_DIR/bag_info" "$out/in_process/bag" | sed -n 's/.*Topic: [^ ]*policy\/step .*Count: \([0-9]*\).*/\1/p')
dds_decisions=$("$AUV_BIN_DIR/bag_info" "$out/dds/bag" | sed -n 's/.*Topic: [^ ]*policy\/step .*Count: \([0-9]*\).*/\1/p')
played_s=$(grep -o "^bag_play: published [0-9]* messages in [0-9.]* s" "$out/dds.log" | awk '{print $6}')
in_process_s=$(grep -o "rewards in [0-9.]* s" "$out/in_process.log" | awk '{print $3}')
awk -v d="$decisions" -v dd="$dds_decisions" -v t0="$t0" -v t1="$t1" -v t2="$t2" \
    -v played="$played_s" -v q="$in_process_s" -v rate="$rate" -v bag="$bag" 'BEGIN {
    a = t1 - t0; b = t2 - t1; p = played
    printf "replay of %s (%d decisions; DDS at x%s), same summary both ways\n", bag, d, rate
    printf "%-26s %12s %12s %8s\n", "", "DDS", "in-process", "ratio"
    printf "%-26s %10.0f/s %10.0f/s %7.0fx\n", "whole script (decisions)", dd / a, d / b, (d / b) / (dd / a)
    printf "%-26s %10.0f/s %10.0f/s %7.0fx\n", "replay alone (decisions)", dd / p, d / q, (d / q) / (dd / p)
}'
