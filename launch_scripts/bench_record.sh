#!/usr/bin/env bash
# Recording throughput over DDS: 640x480 rgb8 images published at 30 Hz and flat out,
# recorded by bag_record with none/zstd/lz4 chunks, inside the private network
# namespace (DESIGN.md's network rule): sent, recorded, dropped, MB/s.
#
# usage: launch_scripts/bench_record.sh
set -euo pipefail
case "${1:-}" in
    -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
esac
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
cargo build --release -p auv_bag --bin bag_record
exec launch_scripts/netns.sh cargo bench -p auv_bag --bench record_dds
