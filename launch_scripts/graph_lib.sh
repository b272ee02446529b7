# Sourced by the launch scripts: build the node binaries, start nodes with one log
# each, notice a node that died, and stop everything that was started (on exit, on
# Ctrl-C). Set `script` to the calling script's name before sourcing. With AUV_BIN_DIR
# set (the tests point it at their own build), binaries are taken from there and
# nothing is built.
#
#   graph_build                       release build of the graph's binaries
#   graph_init                        log folder ($graph_logs) and the exit traps
#   graph_start LABEL BINARY ARGS...  start a node; its log is $graph_logs/LABEL.log
#   graph_stop LABEL [SIGNAL]         stop it (default INT) and wait for it
#   graph_check LABEL...              exit 1 with the log's tail if one has died
#   graph_log_tail LABEL              a log's last lines, backtrace frames left out
#   graph_wait LABEL WATCH...         wait for LABEL to exit while checking WATCH
#   graph_fresh_out DIR MARKER        empty DIR for a new output, refusing a DIR that
#                                     is not empty and holds no MARKER (not ours)
graph_repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
graph_bin=${AUV_BIN_DIR:-${CARGO_TARGET_DIR:-$graph_repo/target}/release}
declare -A graph_pids=()

graph_build() {
    [[ -z ${AUV_BIN_DIR:-} ]] || return 0
    echo "$script: building girona_sim, sonar_publisher, beacon_publisher, camera_publisher, policy_node, reward_node, bag_record, bag_info (release)..." >&2
    (cd "$graph_repo" && cargo build --release -q -p auv_sim -p auv_sensors -p auv_policy \
        -p auv_reward -p auv_bag --bin girona_sim --bin sonar_publisher --bin beacon_publisher --bin camera_publisher --bin policy_node \
        --bin reward_node --bin bag_record --bin bag_info)
}

graph_init() {
    graph_logs=$(mktemp -d "/tmp/${script%.sh}.XXXXXX")
    trap graph_cleanup EXIT
    trap 'echo "$script: interrupted" >&2; exit 130' INT TERM
}

graph_start() {
    local label=$1 binary=$2
    shift 2
    "$graph_bin/$binary" "$@" > "$graph_logs/$label.log" 2>&1 &
    graph_pids[$label]=$!
}

graph_stop() {
    local label=$1 signal=${2:-INT} pid=${graph_pids[$1]:-}
    [[ -n $pid ]] || return 0
    kill "-$signal" "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    unset "graph_pids[$label]"
}

graph_log_tail() {
    grep -v -E '^ *([0-9]+: | +at )' "$graph_logs/$1.log" | tail -n 5 >&2
}

graph_check() {
    local label
    for label in "$@"; do
        if ! kill -0 "${graph_pids[$label]}" 2>/dev/null; then
            echo "$script: $label died; its log ($graph_logs/$label.log) ends with:" >&2
            graph_log_tail "$label"
            exit 1
        fi
    done
}

graph_wait() {
    local label=$1
    shift
    while kill -0 "${graph_pids[$label]}" 2>/dev/null; do
        graph_check "$@"
        sleep 0.5
    done
    if ! wait "${graph_pids[$label]}"; then
        echo "$script: $label failed; its log ($graph_logs/$label.log) ends with:" >&2
        graph_log_tail "$label"
        exit 1
    fi
    unset "graph_pids[$label]"
}

graph_fresh_out() {
    local dir=$1 marker=$2
    if [[ -d $dir && -n $(ls -A "$dir") && ! -f $dir/$marker ]]; then
        echo "$script: $dir exists and is not an earlier ${script%.sh} output; choose another --out" >&2
        exit 2
    fi
    rm -rf "$dir"
    mkdir -p "$dir"
}

graph_cleanup() {
    local pid
    for pid in "${graph_pids[@]}"; do kill "$pid" 2>/dev/null || true; done
    wait 2>/dev/null || true
}
