#!/usr/bin/env bash
# Fuzzes every decoder of outside data with libFuzzer (cargo-fuzz): CDR messages, MCAP
# bags and their YAML, camera images, ONNX models, scenario and vehicle YAML, ROS
# arguments and parameter files (fuzz/src, one target each). Starts from the committed
# corpus fuzz/corpus/<target>; prints executions, time and corpus size per target and
# exits 1 on the first crash (a panic, a sanitizer report, a hang over 10 s, one
# allocation over 512 MB or 2 GB resident), with the input saved and the replay command.
#
# usage: launch_scripts/fuzz.sh [--seconds S] [--grow] [--minimize] [TARGET...]
#   --seconds S   fuzzing time per target (default 60)
#   --grow        add what fuzzing finds to fuzz/corpus (default: into a scratch folder,
#                 so the committed corpus is only read)
#   --minimize    afterwards, shrink fuzz/corpus/<target> to the inputs that add
#                 coverage (cargo fuzz cmin)
#   TARGET        cdr mcap bag_yaml image onnx scenario vehicle params (default all)
# Installs cargo-fuzz if missing. The toolchain is stable: RUSTC_BOOTSTRAP=1 lets
# cargo-fuzz's AddressSanitizer build use it (ASan also checks the C codecs zstd and lz4).
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
cd "$repo"
seconds=60
grow=0
minimize=0
targets=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --seconds) seconds=$2; shift ;;
        --grow) grow=1 ;;
        --minimize) minimize=1 ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        -*) echo "fuzz.sh: unknown option $1 (see --help)" >&2; exit 2 ;;
        *) targets+=("$1") ;;
    esac
    shift
done
all=(cdr mcap bag_yaml image onnx scenario vehicle params)
[[ ${#targets[@]} -gt 0 ]] || targets=("${all[@]}")
for t in "${targets[@]}"; do
    [[ " ${all[*]} " == *" $t "* ]] || { echo "fuzz.sh: unknown target $t (targets: ${all[*]})" >&2; exit 2; }
done
[[ $seconds =~ ^[1-9][0-9]*$ ]] || { echo "fuzz.sh: --seconds needs a positive integer, got $seconds" >&2; exit 2; }

export PATH="$HOME/.cargo/bin:$PATH"
if ! cargo fuzz --version >/dev/null 2>&1; then
    echo "fuzz.sh: installing cargo-fuzz" >&2
    cargo install cargo-fuzz --version 0.13.2 --locked --quiet
fi
export RUSTC_BOOTSTRAP=1
fuzz_dir=fuzz/libfuzzer
target_dir=${AUV_FUZZ_TARGET_DIR:-$HOME/.cache/auv/fuzz-target}
artifacts=$repo/fuzz/artifacts
cargo_fuzz() { cargo fuzz "$1" --fuzz-dir "$fuzz_dir" --target-dir "$target_dir" "${@:2}"; }

echo "fuzz.sh: building the targets (AddressSanitizer, release)" >&2
cargo_fuzz build >&2

scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
printf '%-10s %12s %8s %10s %8s\n' target executions exec/s "time [s]" corpus
for t in "${targets[@]}"; do
    corpus=fuzz/corpus/$t
    mkdir -p "$corpus" "$artifacts/$t"
    if [[ $grow == 1 ]]; then dirs=("$corpus"); else mkdir -p "$scratch/$t"; dirs=("$scratch/$t" "$corpus"); fi
    log=$scratch/$t.log
    start=$(date +%s)
    if ! cargo_fuzz run "$t" "${dirs[@]}" -- -max_total_time="$seconds" -timeout=10 \
        -rss_limit_mb=2048 -malloc_limit_mb=512 -print_final_stats=1 -artifact_prefix="$artifacts/$t/" >"$log" 2>&1; then
        tail -40 "$log" >&2
        crash=$(grep -o "Test unit written to .*" "$log" | tail -1 | sed 's/Test unit written to //')
        echo "fuzz.sh: target $t crashed; input ${crash:-(see the log above)}" >&2
        echo "fuzz.sh: replay: cargo fuzz run --fuzz-dir $fuzz_dir $t ${crash:-<input>}" >&2
        echo "fuzz.sh: once fixed, keep it as a regression: cp ${crash:-<input>} $corpus/" >&2
        exit 1
    fi
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    total=$(find "${dirs[@]}" -type f | wc -l)
    printf '%-10s %12s %8s %10s %8s\n' "$t" "$execs" "$rate" "$(( $(date +%s) - start ))" "$total"
    if [[ $minimize == 1 ]]; then
        cargo_fuzz cmin "$t" "$corpus" >"$log" 2>&1 || { tail -20 "$log" >&2; exit 1; }
        echo "  minimized $corpus: $(ls "$corpus" | wc -l) inputs" >&2
    fi
done
