#!/usr/bin/env bash
# The same training config and env-step budget, single-host (ppo_train train) and
# distributed (launch_scripts/distributed.sh: a learner and N workers on hosts of
# their own), for each of several seeds; prints each run's held-out success (the
# config's eval episodes and seed) and wall time, and writes them to DIR/summary.txt.
# One seed says little: PPO from one start is bimodal on maze_short (docs/distributed.md).
#
#   launch_scripts/compare_distributed.sh --config FILE --out DIR [--seeds "1 2 3 4"]
#       [--workers N] [--total-steps S]
#
# Needs root (network namespaces); builds ppo_train and rollout_worker (release)
# unless AUV_BIN_DIR names a folder that has them.
set -euo pipefail
script=compare_distributed.sh
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
seeds="1 2 3 4" workers=3 total= config= out=
while [[ $# -gt 0 ]]; do
    case "$1" in
        --config) config=$2; shift ;;
        --out) out=$2; shift ;;
        --seeds) seeds=$2; shift ;;
        --workers) workers=$2; shift ;;
        --total-steps) total=$2; shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[[ -n $config && -n $out ]] || { echo "$script: --config FILE and --out DIR are needed (see --help)" >&2; exit 2; }
[[ -f $config ]] || { echo "$script: no such file: $config" >&2; exit 2; }
bin=${AUV_BIN_DIR:-}
if [[ -z $bin ]]; then
    echo "$script: building ppo_train and rollout_worker (release)..." >&2
    (cd "$repo" && cargo build --release -q -p auv_train --bin ppo_train --bin rollout_worker)
    bin=${CARGO_TARGET_DIR:-$repo/target}/release
fi
mkdir -p "$out"
out=$(realpath "$out")
budget=()
[[ -z $total ]] || budget=(--total-steps "$total")
success() {
    python3 -c 'import json,sys; print(round(100 * json.load(open(sys.argv[1]))["success_rate"], 1))' "$1"
}
summary=$out/summary.txt
printf '%-6s %-22s %-22s\n' seed "single-host success" "distributed success" > "$summary"
for s in $seeds; do
    t0=$(date +%s)
    "$bin/ppo_train" train --config "$config" --seed "$s" "${budget[@]}" --out "$out/single_$s" \
        > "$out/single_$s.log" 2>&1
    t1=$(date +%s)
    AUV_BIN_DIR=$bin "$repo/launch_scripts/distributed.sh" --config "$config" --seed "$s" \
        --workers "$workers" "${budget[@]}" --out "$out/distributed_$s" \
        > "$out/distributed_$s.log" 2>&1
    t2=$(date +%s)
    line=$(printf '%-6s %-22s %-22s' "$s" "$(success "$out/single_$s/eval.json") % ($((t1 - t0)) s)" \
        "$(success "$out/distributed_$s/learner/eval.json") % ($((t2 - t1)) s)")
    echo "$line" >> "$summary"
    echo "$script: $line" >&2
done
cat "$summary"
