#!/usr/bin/env bash
# Reproduces the shipped pipeline policy: trains nodes/train/configs/pipeline.yaml
# (recurrent PPO of the CNN-LSTM on a new generated pipe every episode), evaluates it
# on 50 held-out generated pipes from the training's start distribution (within 1 m
# and 0.3 rad of the pipe) and from starts within 0.5 m and 0.15 rad, and on the two
# fixed bent pipes, and copies model, config, curve and evaluations into
# nodes/policy/models/ (pipeline.onnx, pipeline.yaml, pipeline_curve.png,
# pipeline_eval.json, pipeline_eval_near_start.json, pipeline_eval_fixed.json).
#
#   launch_scripts/train_pipeline.sh [--out DIR] [--total-steps N]
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
out=runs/pipeline
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --out) out=$2; shift ;;
        --total-steps) extra+=(--total-steps "$2"); shift ;;
        -h|--help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
        *) echo "train_pipeline.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
cargo build --release -q -p auv_train --bin ppo_train
bin=${CARGO_TARGET_DIR:-target}/release/ppo_train
config=nodes/train/configs/pipeline.yaml
models=nodes/policy/models
mkdir -p "$models"
start=$(date +%s)
"$bin" train --config "$config" --out "$out" "${extra[@]}"
echo "trained in $(( $(date +%s) - start )) s wall" | tee "$out/wall.txt"
cp "$out/model.onnx" "$models/pipeline.onnx"
cp "$config" "$models/pipeline.yaml"
cp "$out/curve.png" "$models/pipeline_curve.png"
cp "$out/eval.json" "$models/pipeline_eval.json"
"$bin" eval "$models/pipeline.onnx" --scenario scenarios/pipeline_generated.yaml \
    --episodes 50 --start-jitter 0.5 0.15 --config "$config" --json \
    > "$models/pipeline_eval_near_start.json"
for s in pipeline_bend pipeline_s_curve; do
    "$bin" eval "$models/pipeline.onnx" --scenario "scenarios/$s.yaml" --episodes 10 \
        --config "$config" --json > "$out/eval_$s.json"
done
python3 - "$out" "$models/pipeline_eval_fixed.json" <<'PY'
import json, sys
out, dest = sys.argv[1], sys.argv[2]
rows = {}
for name in ("pipeline_bend", "pipeline_s_curve"):
    r = json.load(open(f"{out}/eval_{name}.json"))
    rows[name] = {k: v for k, v in r.items() if k != "per_episode"}
json.dump(rows, open(dest, "w"), indent=2)
print(json.dumps(rows, indent=2))
PY
