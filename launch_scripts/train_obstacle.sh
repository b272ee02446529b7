#!/usr/bin/env bash
# Reproduces the shipped obstacle policy: trains nodes/train/configs/obstacle.yaml,
# evaluates it on 100 held-out episodes and copies model, config, curve and evaluation
# into nodes/policy/models/ (obstacle.onnx, obstacle.yaml, obstacle_curve.png,
# obstacle_eval.json). With --ablations it also trains the paper's two ablations (no
# one-hot target code; arrival and collision reward only) on the same budget and writes
# their evaluations to nodes/policy/models/obstacle_ablations.json. With --beacon it
# trains the beacon variant instead (nodes/train/configs/obstacle_beacon.yaml, a new
# generated maze every episode, evaluated on 100 held-out mazes) into
# obstacle_beacon.onnx, .yaml, _curve.png and _eval.json.
#
#   launch_scripts/train_obstacle.sh [--ablations | --beacon] [--out DIR] [--total-steps N]
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
out=
ablations=0
name=obstacle
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --ablations) ablations=1 ;;
        --beacon) name=obstacle_beacon ;;
        --out) out=$2; shift ;;
        --total-steps) extra+=(--total-steps "$2"); shift ;;
        -h|--help) sed -n '2,12p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "train_obstacle.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
cargo build --release -q -p auv_train --bin ppo_train
bin=${CARGO_TARGET_DIR:-target}/release/ppo_train
[[ $ablations == 1 && $name == obstacle_beacon ]] && { echo "train_obstacle.sh: --ablations and --beacon do not go together" >&2; exit 2; }
out=${out:-runs/$name}
config=nodes/train/configs/$name.yaml
models=nodes/policy/models
mkdir -p "$models"
start=$(date +%s)
"$bin" train --config "$config" --out "$out/paper" "${extra[@]}"
echo "trained in $(( $(date +%s) - start )) s wall" | tee "$out/paper/wall.txt"
cp "$out/paper/model.onnx" "$models/$name.onnx"
cp "$config" "$models/$name.yaml"
cp "$out/paper/curve.png" "$models/${name}_curve.png"
cp "$out/paper/eval.json" "$models/${name}_eval.json"
if [[ $ablations == 1 ]]; then
    "$bin" train --config "$config" --out "$out/no_one_hot" --no-one-hot "${extra[@]}"
    "$bin" train --config "$config" --out "$out/sparse_reward" --sparse-reward "${extra[@]}"
    python3 - "$out" "$models/obstacle_ablations.json" <<'PY'
import json, sys
out, dest = sys.argv[1], sys.argv[2]
rows = {}
for name in ("paper", "no_one_hot", "sparse_reward"):
    r = json.load(open(f"{out}/{name}/eval.json"))
    rows[name] = {k: r[k] for k in ("model_version", "episodes", "first_seed", "success_rate",
                                    "collision_rate", "timeout_rate", "mean_time_to_finish_s",
                                    "mean_waypoints_reached")}
json.dump(rows, open(dest, "w"), indent=2)
print(json.dumps(rows, indent=2))
PY
fi
