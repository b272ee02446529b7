#!/usr/bin/env bash
# Decision latency of policy_node's runner (tract: encode + infer + map) side by side
# with onnxruntime (Python, one thread) on the same ONNX files: the obstacle MLP and
# the 84x84 CNN-LSTM of the contract test models.
#
# usage: launch_scripts/bench_policy.sh [--runs N]     (default 1000 runs each)
# Creates the test venv (onnx, onnxruntime) if needed; builds in release mode.
set -euo pipefail
case "${1:-}" in
    -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
esac
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
source launch_scripts/setup_venv.sh
exec cargo bench -p auv_policy --bench decide -- "$@"
