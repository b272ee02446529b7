#!/usr/bin/env bash
# Training on a GPU, measured: builds ppo_train and the update benchmark with a GPU
# feature of auv_train, then, on the GPU and on this machine's CPU in the same run, the
# PPO minibatch updates of both networks and a short run of the pipeline task's whole
# training iterations (rollouts on the CPU, the CNN-LSTM forward and update on the
# device), printing env steps/s and the GPU / CPU ratio.
#
# usage: launch_scripts/bench_gpu.sh [--device vulkan:N | cuda:N] [--steps N] [--build-only]
#   --device: the GPU (default vulkan:0); its backend is the feature built
#   --steps: env steps of each pipeline run (default 8192: 8 iterations)
#   --build-only: build, do not measure (what a machine without a GPU can check)
# vulkan (burn's wgpu backend on Vulkan) builds from crates.io alone and loads
# libvulkan at run time. cuda loads libcuda at run time (without nvcc on the PATH the
# CUDA version compiled for is CUDARC_CUDA_VERSION, default 12080), but its build
# downloads an LLVM bundle from github.com.
set -euo pipefail
device=vulkan:0
steps=8192
build_only=0
while [[ $# -gt 0 ]]; do
    case "$1" in
        --device) device=$2; shift ;;
        --steps) steps=$2; shift ;;
        --build-only) build_only=1 ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "bench_gpu.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
feature=${device%%:*}
case "$feature" in
    vulkan) ;;
    cuda) command -v nvcc > /dev/null || export CUDARC_CUDA_VERSION=${CUDARC_CUDA_VERSION:-12080} ;;
    *) echo "bench_gpu.sh: --device $device: not a GPU (vulkan:N or cuda:N)" >&2; exit 2 ;;
esac
echo "bench_gpu.sh: building ppo_train and the update benchmark with --features $feature (release)..." >&2
cargo build --release -q -p auv_train --features "$feature" --bin ppo_train
cargo bench -q -p auv_train --features "$feature" --bench update --no-run
[[ $build_only == 1 ]] && { echo "bench_gpu.sh: built" >&2; exit 0; }

target=${CARGO_TARGET_DIR:-$repo/target}
bench=$(cargo bench -q -p auv_train --features "$feature" --bench update --no-run --message-format=json \
    | sed -n 's/.*"executable":"\([^"]*\)".*/\1/p' | tail -n 1)
for d in "$device" cpu; do
    echo "== PPO updates on $d" >&2
    "$bench" --only obstacle-update --only pipeline-update --threads "$(nproc)" --device "$d"
done
out=$(mktemp -d "${TMPDIR:-/tmp}/bench_gpu.XXXXXX")
trap 'rm -rf "$out"' EXIT
declare -A rate
for d in "$device" cpu; do
    echo "== pipeline training, $steps env steps on $d" >&2
    "$target/release/ppo_train" train --config nodes/train/configs/pipeline.yaml --out "$out/$d" \
        --device "$d" --stop-at-steps "$steps" --no-eval > "$out/$d.log" 2>&1 \
        || { echo "bench_gpu.sh: the run on $d failed:" >&2; tail -n 5 "$out/$d.log" >&2; exit 1; }
    # Whole iterations after the first (which includes the device's warm-up).
    rate[$d]=$(awk -F, 'NR > 2 { s += $4; n++ } END { if (n) printf "%.0f", s / n }' "$out/$d/metrics.csv")
    echo "pipeline training on $d: ${rate[$d]} env steps/s (whole iterations after the first)"
done
awk -v g="${rate[$device]}" -v c="${rate[cpu]}" -v d="$device" \
    'BEGIN { if (c > 0) printf "pipeline training, %s / cpu = %.2f\n", d, g / c }'
