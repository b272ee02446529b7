#!/usr/bin/env bash
# Trainer throughput in one run: PPO minibatch updates of the obstacle MLP and of the
# pipeline CNN-LSTM (burn) beside PyTorch on the CPU with the same shapes, on 1 thread
# and on 2 (both sides pinned to the same CPUs, rounds of the two taken in turn), and
# the rollout throughput of the vectorised environments.
#
# usage: launch_scripts/bench_train.sh [--seconds S] [--rounds R] [--threads N]
#        [--only CASE]...   (default 2 s x 5 rounds, 1 and 2 threads, every case)
# Creates the PyTorch venv (about 2.5 GB from PyPI, see setup_torch_venv.sh) if needed;
# builds in release mode.
set -euo pipefail
case "${1:-}" in
    -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
esac
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
source launch_scripts/setup_torch_venv.sh
exec cargo bench -p auv_train --bench update -- "$@"
