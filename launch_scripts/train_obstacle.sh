#!/usr/bin/env bash
# Reproduces the shipped obstacle policy in two stages: the paper's PPO on the exact
# state (nodes/train/configs/obstacle_ideal.yaml, into OUT/ideal), then that model
# fine-tuned under the vehicle's navigation noise with randomised dynamics
# (nodes/train/configs/obstacle.yaml, --init, into OUT/paper), evaluated on 100
# held-out episodes; stage 1 ships as nodes/policy/models/obstacle_ideal.onnx (and
# .yaml; the sample bags were recorded with it), and model, config, curve and
# evaluation of stage 2 as obstacle.onnx, obstacle.yaml, obstacle_curve.png and
# obstacle_eval.json. With --ablations stage 1 is evaluated too, and the paper's two
# ablations of it (no one-hot target code; arrival and collision reward only) are
# trained on its budget; the three evaluations go to
# nodes/policy/models/obstacle_ablations.json. With --beacon it
# trains the beacon variant instead, in three stages: PPO with
# nodes/train/configs/obstacle_beacon.yaml (a new generated maze every episode; its
# curve, metrics and held-out evaluation ship as obstacle_beacon_ppo_curve.png,
# _ppo_metrics.csv and _ppo_eval.json), behaviour cloning of 150 demonstrations of the
# onboard pilot starting from that model (6 iterations; its config and evaluation ship
# as obstacle_beacon_clone.yaml and _clone_eval.json), then online PPO from the clone
# under the vehicle's navigation noise with randomised dynamics
# (nodes/train/configs/obstacle_beacon_noise.yaml), which ships as obstacle_beacon.onnx
# with its config, curve, metrics and held-out evaluation.
#
#   launch_scripts/train_obstacle.sh [--ablations | --beacon] [--out DIR] [--total-steps N]
#   (--total-steps: stage 1, the ablations, or the beacon PPO stage)
set -euo pipefail
source "$(dirname "$0")/train_lib.sh"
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
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "train_obstacle.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[[ $ablations == 1 && $name == obstacle_beacon ]] && { echo "train_obstacle.sh: --ablations and --beacon do not go together" >&2; exit 2; }
out=${out:-runs/$name}
config=nodes/train/configs/$name.yaml
if [[ $name == obstacle_beacon ]]; then
    train_and_ship "$name" "$config" "$out/ppo" "${extra[@]}"
    for f in eval.json curve.png metrics.csv; do
        mv "$models/${name}_$f" "$models/${name}_ppo_$f"
    done
    "$train_bin" train --config "$config" --out "$out/clone" --init "$out/ppo/model.onnx" \
        --pilot-episodes 150 --behaviour-cloning --iterations 6
    cp "$out/clone/config.yaml" "$models/${name}_clone.yaml"
    cp "$out/clone/eval.json" "$models/${name}_clone_eval.json"
    train_and_ship "$name" nodes/train/configs/obstacle_beacon_noise.yaml "$out/noise" \
        --init "$out/clone/model.onnx"
    exit 0
fi
ideal=nodes/train/configs/obstacle_ideal.yaml
cargo build --release -q -p auv_train --bin ppo_train
stage1_eval=(--no-eval)
[[ $ablations == 1 ]] && stage1_eval=()
"$train_bin" train --config "$ideal" --out "$out/ideal" "${stage1_eval[@]}" "${extra[@]}"
cp "$out/ideal/model.onnx" "$models/obstacle_ideal.onnx"
cp "$ideal" "$models/obstacle_ideal.yaml"
train_and_ship "$name" "$config" "$out/paper" --init "$out/ideal/model.onnx"
if [[ $ablations == 1 ]]; then
    "$train_bin" train --config "$ideal" --out "$out/no_one_hot" --no-one-hot "${extra[@]}"
    "$train_bin" train --config "$ideal" --out "$out/sparse_reward" --sparse-reward "${extra[@]}"
    merge_evals "$models/obstacle_ablations.json" paper="$out/ideal/eval.json" \
        no_one_hot="$out/no_one_hot/eval.json" sparse_reward="$out/sparse_reward/eval.json"
fi
