#!/usr/bin/env bash
# Side-by-side benchmark of the reward's centre-line extraction against OpenCV
# (opencv-python-headless, one thread) on the same rendered frames at 128x128,
# 320x240 and 640x480: per-stage medians and the OpenCV/ours ratio.
#
# usage: launch_scripts/bench_hough.sh [--frames N] [--repeat N]
#   --frames N   frames per size (default 12)
#   --repeat N   timed runs per frame (default 50)
# Creates the test venv (with OpenCV) if needed; builds in release mode.
set -euo pipefail
case "${1:-}" in
    -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
esac
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
source launch_scripts/setup_venv.sh
exec cargo bench -p auv_reward --bench extract -- "$@"
