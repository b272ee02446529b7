#!/usr/bin/env bash
# Soak test: the closed obstacle loop (girona_sim in lockstep, sonar_publisher,
# reward_node, policy_node with the shipped model, bag_record on the reliable control
# topics) for a long time, sampling every node's resident memory, threads and open
# file descriptors. Prints the first sample after the warm-up, the last one and the
# peak per node, the messages recorded per topic and what the recorder missed, and
# exits 1 if a node died, memory, threads or descriptors grew, or a reliable topic
# lost messages.
#
# usage: launch_scripts/soak.sh [--minutes M] [--warmup S] [--period S] [--out DIR]
#            [--domain ID] [--depth N] [--params FILE]
#   --minutes M   how long to run (default 30)
#   --warmup S    seconds before the reference sample (default 30)
#   --period S    seconds between samples (default 10)
#   --out DIR     samples.csv, the bag and the logs (default runs/soak; emptied first)
#   --domain ID   ROS_DOMAIN_ID (default 46)
#   --depth N     the recorder's subscription queue depth (default: bag_record's)
#   --params F    node parameters (ROS 2 params-file YAML; default
#                 launch_scripts/params/obstacle_avoidance.yaml)
set -euo pipefail
script=soak.sh
source "$(dirname "$0")/graph_lib.sh"
cd "$graph_repo"
minutes=30
warmup=30
period=10
out=runs/soak
domain=46
depth=()
params=launch_scripts/params/obstacle_avoidance.yaml
args=("$@")
while [[ $# -gt 0 ]]; do
    case "$1" in
        --minutes) minutes=$2; shift ;;
        --warmup) warmup=$2; shift ;;
        --period) period=$2; shift ;;
        --out) out=$2; shift ;;
        --domain) domain=$2; shift ;;
        --depth) depth=(--depth "$2"); shift ;;
        --params) params=$2; shift ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[[ -f $params ]] || { echo "$script: no such file: $params" >&2; exit 2; }
if [[ ${AUV_IN_NETNS:-} != 1 ]]; then
    graph_build
    AUV_IN_NETNS=1 exec launch_scripts/netns.sh "$0" "${args[@]}"
fi
graph_init
graph_fresh_out "$out" samples.csv
out=$(realpath "$out")
export ROS_DOMAIN_ID=$domain ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
scenario=$(realpath scenarios/maze_simple.yaml)
model=$(realpath nodes/policy/models/obstacle.onnx)
params=$(realpath "$params")
seed=1099511627776
topics=(/girona500/thrusters/setpoints /girona500/policy/step /girona500/episode/events /girona500/reward)
graph_start bag_record bag_record "${topics[@]}" -o "$out/bag" --compression zstd --stats-period 60 \
    "${depth[@]}"
graph_start sonar_publisher sonar_publisher --ros-args --params-file "$params" \
    -p scenario:="$scenario" -p seed:="$seed"
graph_start policy_node policy_node --ros-args --params-file "$params" -p model:="$model" \
    -p sync_wait_s:=2.0
graph_start reward_node reward_node --ros-args --params-file "$params" -p mode:=obstacle
sleep 1
graph_start girona_sim girona_sim --ros-args --params-file "$params" \
    -p scenario:="$scenario" -p seed:="$seed" \
    -p mode:=lockstep
nodes=(girona_sim sonar_publisher policy_node reward_node bag_record)
# UDP datagrams the kernel dropped for a full socket receive buffer, in this
# namespace: tells loss on the wire (loopback) from loss inside the middleware.
rcvbuf_errors() { awk '$1 == "Udp:" && $2 ~ /^[0-9]/ {print $6}' /proc/net/snmp; }
rcvbuf_start=$(rcvbuf_errors)
echo "soaking for $minutes min, samples every $period s in $out/samples.csv, logs in $graph_logs" >&2
echo "t_s,node,rss_kib,threads,fds" > "$out/samples.csv"
sample() {
    local t=$1 name pid
    for name in "${nodes[@]}"; do
        pid=${graph_pids[$name]}
        local rss threads fds
        rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status")
        threads=$(awk '/^Threads:/ {print $2}' "/proc/$pid/status")
        fds=$(ls "/proc/$pid/fd" | wc -l)
        echo "$t,$name,$rss,$threads,$fds" >> "$out/samples.csv"
    done
}
start=$(date +%s)
end=$((start + minutes * 60))
next=$((start + warmup))
while (( $(date +%s) < end )); do
    graph_check "${nodes[@]}"
    if (( $(date +%s) >= next )); then
        sample $(( $(date +%s) - start ))
        next=$((next + period))
    fi
    sleep 1
done
sample $(( $(date +%s) - start ))
episodes=$(grep -c ": Reset (" "$graph_logs/girona_sim.log" || true)
graph_stop girona_sim
sleep 1.5
graph_stop policy_node
graph_stop bag_record
graph_stop sonar_publisher
graph_stop reward_node
recorder=$(grep "^bag_record: wrote" "$graph_logs/bag_record.log" | tail -n 1)
echo "$recorder"
echo "UDP receive-buffer overflows during the run: $(( $(rcvbuf_errors) - rcvbuf_start )) datagrams"
status=0
# First (after the warm-up) and last sample, peak, per node; growth limits.
awk -F, -v status_file="$out/status" '
    NR > 1 {
        if (!($2 in first)) { first[$2] = $0 }
        last[$2] = $0
        if ($3 > peak[$2]) peak[$2] = $3
    }
    END {
        bad = 0
        printf "%-16s %12s %12s %12s %8s %8s %6s %6s\n", "node", "RSS start", "RSS end", "RSS peak", "threads", "", "fds", ""
        for (n in first) {
            split(first[n], a, ","); split(last[n], b, ",")
            printf "%-16s %9d KiB %9d KiB %9d KiB %4d -> %-4d %4d -> %-4d\n", n, a[3], b[3], peak[n], a[4], b[4], a[5], b[5]
            if (b[3] > a[3] * 1.2 + 10240 || b[4] > a[4] + 2 || b[5] > a[5] + 4) {
                print "  " n ": grew beyond the limits (RSS +20 % + 10 MiB, threads +2, fds +4)"
                bad = 1
            }
        }
        print bad > status_file
    }' "$out/samples.csv"
(( $(cat "$out/status") == 0 )) || status=1
rm -f "$out/status"
"$graph_bin/bag_info" "$out/bag" | grep "Topic:" | sed 's/^ *Topic information://'
dropped=$(echo "$recorder" | sed -n 's/.* \([0-9]*\) dropped.*/\1/p')
echo "summary: $minutes min, $episodes episodes, recorder missed ${dropped:-?} messages"
if [[ ${dropped:-1} != 0 ]]; then
    echo "$script: the recorder missed messages on reliable topics" >&2
    status=1
fi
exit $status
