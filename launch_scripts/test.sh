#!/usr/bin/env bash
# Runs every test of the project on a fresh machine: installs what is missing (the
# Python test venv, iproute2, nftables, cargo-fuzz), checks formatting and lints, builds,
# checks the CDR goldens and type hashes against the installed rclpy, runs all tests
# inside a private loopback-only network namespace (see DESIGN.md's network rule), then
# fuzzes each fuzz target briefly (AUV_FUZZ_SECONDS, default 15).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
export CARGO_TARGET_DIR=${CARGO_TARGET_DIR:-$HOME/.cache/auv/target}
start=$(date +%s)
step() { echo "== test.sh [$(( $(date +%s) - start ))s] $*" >&2; }

if ! command -v ip >/dev/null || ! command -v unshare >/dev/null || ! command -v nft >/dev/null; then
    step "installing iproute2, util-linux and nftables (the lossy-link test)"
    apt-get update -qq && apt-get install -y -qq iproute2 util-linux nftables >/dev/null
fi
# Build folders outside the clone outlive it and keep every artifact they ever built:
# past $AUV_TARGET_LIMIT_GB (default 40) their incremental caches go (only our crates
# rebuild), and if that is not enough the folder is emptied. Only cargo's own build
# folders (those with its CACHEDIR.TAG) are touched.
limit_kb=$(( ${AUV_TARGET_LIMIT_GB:-40} * 1048576 ))
size_kb() { du -sk "$1" | cut -f1; }
prune() {
    local dir=$1
    [[ -f $dir/CACHEDIR.TAG ]] && (( $(size_kb "$dir") > limit_kb )) || return 0
    step "pruning $dir ($(( $(size_kb "$dir") / 1048576 )) GB): incremental caches"
    rm -rf "$dir"/*/incremental
    if (( $(size_kb "$dir") > limit_kb )); then
        step "emptying $dir ($(( $(size_kb "$dir") / 1048576 )) GB): it is rebuilt from nothing"
        rm -rf "$dir"
    fi
}
prune "$CARGO_TARGET_DIR"
prune "${AUV_FUZZ_TARGET_DIR:-$HOME/.cache/auv/fuzz-target}"

step "python venv"
source launch_scripts/setup_venv.sh

step "cargo fmt --check"
cargo fmt --all -- --check
step "cargo clippy"
cargo clippy --workspace --all-targets --quiet -- -D warnings
step "cargo build (tests)"
cargo test --workspace --no-run --quiet

step "CDR goldens against rclpy"
"$AUV_VENV/bin/python" tests/python/gen_cdr_goldens.py --check

step "RIHS01 type hashes against the venv's rosidl generator"
"$AUV_VENV/bin/python" tests/python/gen_type_hashes.py --check

step "cargo test (private network namespace)"
launch_scripts/netns.sh cargo test --workspace --offline "$@"

# The corpora were replayed by cargo test (auv_fuzz); here each target is fuzzed.
step "fuzz each target for ${AUV_FUZZ_SECONDS:=15} s (libFuzzer + AddressSanitizer)"
launch_scripts/fuzz.sh --seconds "$AUV_FUZZ_SECONDS"
step "all tests passed"
