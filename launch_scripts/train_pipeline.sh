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
source "$(dirname "$0")/train_lib.sh"
out=runs/pipeline
extra=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --out) out=$2; shift ;;
        --total-steps) extra+=(--total-steps "$2"); shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "train_pipeline.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
config=nodes/train/configs/pipeline.yaml
train_and_ship pipeline "$config" "$out" "${extra[@]}"
"$train_bin" eval "$models/pipeline.onnx" --scenario scenarios/pipeline_generated.yaml \
    --episodes 50 --start-jitter 0.5 0.15 --config "$config" --json \
    > "$models/pipeline_eval_near_start.json"
for s in pipeline_bend pipeline_s_curve; do
    "$train_bin" eval "$models/pipeline.onnx" --scenario "scenarios/$s.yaml" --episodes 10 \
        --config "$config" --json > "$out/eval_$s.json"
done
merge_evals "$models/pipeline_eval_fixed.json" pipeline_bend="$out/eval_pipeline_bend.json" \
    pipeline_s_curve="$out/eval_pipeline_s_curve.json"
