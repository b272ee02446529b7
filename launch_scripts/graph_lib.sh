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
    graph_logs=$(mktemp -d "${TMPDIR:-/tmp}/${script%.sh}.XXXXXX")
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

# The closed loop after its sensor nodes: policy_node, reward_node (mode and extra
# arguments given), bag_record into $record if set, then girona_sim running $episodes
# episodes; girona_sim's episode events and the reward_node lines matching the regex
# $1 are echoed as they come. Reads $params $model $policy_mode $seed $mode $progress
# $record $scenario $episodes.
graph_closed_loop() {
    local live=$1
    shift
    # In lockstep the decision waits for the twist and IMU of its scan (and the reward
    # for its twist and beacon fixes) as long as the simulator waits for the decision,
    # so a late message cannot change the run.
    local sync_wait=0.05
    [[ $mode == lockstep ]] && sync_wait=2.0
    graph_start policy_node policy_node --ros-args --params-file "$params" -p model:="$model" \
        -p mode:="$policy_mode" -p seed:="$seed" -p sync_wait_s:=$sync_wait
    graph_start reward_node reward_node --ros-args --params-file "$params" "$@" \
        -p progress_period_s:="$progress" -p sync_wait_s:=$sync_wait
    if [[ -n $record ]]; then
        graph_start bag_record bag_record -a -o "$record" --compression zstd --stats-period 0 \
            --custom-data auv.seed="$seed"
    fi
    sleep 1
    graph_start girona_sim girona_sim --ros-args --params-file "$params" -p scenario:="$scenario" \
        -p seed:="$seed" -p mode:="$mode" -p max_episodes:="$episodes"
    echo "running $episodes episode(s) of $(basename "$scenario") with $(basename "$model") ($policy_mode), $mode, logs in $graph_logs" >&2
    tail -n +1 -f "$graph_logs/girona_sim.log" --pid "${graph_pids[girona_sim]}" \
        | grep --line-buffered -o "episode [0-9]* at .*" &
    tail -n +1 -f "$graph_logs/reward_node.log" --pid "${graph_pids[girona_sim]}" \
        | grep --line-buffered -o -E "$live" &
    graph_loop_start=$(date +%s)
}

# Waits for girona_sim to finish its episodes (exits non-zero if it or one of the loop's
# nodes, or one of the sensor nodes named, dies), then stops the recorder and prints
# its last line.
graph_closed_loop_wait() {
    graph_wait girona_sim "$@" policy_node reward_node
    sleep 0.2
    if [[ -n $record ]]; then
        graph_stop bag_record
        grep "^bag_record: " "$graph_logs/bag_record.log" | tail -n 1
    fi
}

# Episode events of a kind (Done, Collision, Timeout, WaypointReached) girona_sim logged.
graph_count() {
    grep -c ": $1 (" "$graph_logs/girona_sim.log" || true
}

# Wall seconds since graph_closed_loop started the simulator.
graph_loop_wall() {
    echo $(( $(date +%s) - graph_loop_start ))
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
