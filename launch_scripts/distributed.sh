#!/usr/bin/env bash
# A distributed training run on one machine, laid out as separate hosts: one learner
# host and N worker hosts, each a network namespace with its own address, joined by
# veth pairs to a bridge in a namespace of its own (198.18.0.0/24, from the range
# reserved for network testing; multicast on the bridge only, no default route,
# nothing connected to this machine's interfaces). DDS discovers across the bridge as
# it would across a LAN (ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET). Every namespace is
# removed at the end, also on failure or Ctrl-C. Needs root, iproute2 (and nftables
# for --loss). docs/distributed.md says how to run the same roles on real hosts.
#
#   launch_scripts/distributed.sh --config FILE --out DIR [options]
#
#   --workers N        worker hosts (default 3)
#   --envs E           environments per worker (default: the config's ppo.envs / N)
#   --ahead A          each worker's batches per model version (default 1)
#   --total-steps S    override the config's ppo.total_steps
#   --seed S           override the config's seed (the learner's network and sampling)
#   --loss PCT         nftables drops PCT % of every host's outgoing DDS data packets
#   --domain ID        ROS_DOMAIN_ID (default 46)
#   --no-eval          skip the learner's held-out evaluation
#
# DIR gets learner/ (the run: model.onnx, metrics.csv, workers.json, eval.json, ...),
# worker<i>/ (the models each worker received) and one log per host.
set -euo pipefail
script=distributed.sh
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
workers=3 envs= ahead=1 total= seed= loss=0 domain=46 config= out= eval=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --workers) workers=$2; shift ;;
        --envs) envs=$2; shift ;;
        --ahead) ahead=$2; shift ;;
        --total-steps) total=$2; shift ;;
        --seed) seed=$2; shift ;;
        --loss) loss=$2; shift ;;
        --domain) domain=$2; shift ;;
        --config) config=$2; shift ;;
        --out) out=$2; shift ;;
        --no-eval) eval=(--no-eval) ;;
        -h|--help) sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"; exit 0 ;;
        *) echo "$script: unknown option $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done
[[ -n $config && -n $out ]] || { echo "$script: --config FILE and --out DIR are needed (see --help)" >&2; exit 2; }
[[ -f $config ]] || { echo "$script: no such file: $config" >&2; exit 2; }
[[ $workers =~ ^[0-9]+$ && $workers -ge 1 && $workers -le 200 ]] || { echo "$script: --workers $workers: a number of hosts in 1..200" >&2; exit 2; }
[[ $loss =~ ^[0-9]+$ && $loss -le 100 ]] || { echo "$script: --loss $loss: a whole percentage 0..100" >&2; exit 2; }
[[ $(id -u) == 0 ]] || { echo "$script: needs root (network namespaces)" >&2; exit 2; }
command -v ip > /dev/null || { echo "$script: needs iproute2 (apt-get install iproute2)" >&2; exit 2; }
[[ $loss == 0 ]] || command -v nft > /dev/null || { echo "$script: --loss needs nftables (apt-get install nftables)" >&2; exit 2; }
if [[ -z $envs ]]; then
    per=$(grep -E '^\s+envs:' "$config" | head -1 | awk '{print $2}')
    envs=$(( ${per:-16} / workers ))
    (( envs >= 1 )) || envs=1
fi
bin=${AUV_BIN_DIR:-}
if [[ -z $bin ]]; then
    echo "$script: building ppo_train and rollout_worker (release)..." >&2
    (cd "$repo" && cargo build --release -q -p auv_train --bin ppo_train --bin rollout_worker)
    bin=${CARGO_TARGET_DIR:-$repo/target}/release
fi
config=$(realpath "$config")
mkdir -p "$out"
out=$(realpath "$out")
rm -rf "$out/learner"

tag=$$
bridge=auvbr$tag
hosts=(auvl$tag)
for i in $(seq 1 "$workers"); do hosts+=(auvw${tag}x$i); done
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2> /dev/null || true; done
    for p in "${pids[@]}"; do wait "$p" 2> /dev/null || true; done
    for ns in "${hosts[@]}" "$bridge"; do ip netns del "$ns" 2> /dev/null || true; done
}
trap cleanup EXIT
trap 'exit 130' INT TERM

ip netns add "$bridge"
ip -n "$bridge" link add br0 type bridge mcast_snooping 0
ip -n "$bridge" link set br0 up
for k in "${!hosts[@]}"; do
    ns=${hosts[$k]}
    ip netns add "$ns"
    ip link add "h$tag$k" type veth peer name "b$tag$k"
    ip link set "h$tag$k" netns "$ns" name eth0
    ip link set "b$tag$k" netns "$bridge"
    ip -n "$bridge" link set "b$tag$k" master br0 up
    ip -n "$ns" link set lo up
    ip -n "$ns" addr add "198.18.0.$((k + 1))/24" dev eth0
    ip -n "$ns" link set eth0 up multicast on
    ip -n "$ns" route add 224.0.0.0/4 dev eth0
    if [[ $loss != 0 ]]; then
        ip netns exec "$ns" nft add table inet auv_loss
        ip netns exec "$ns" nft add chain inet auv_loss out '{ type filter hook output priority 0; policy accept; }'
        # DDS user traffic goes to odd ports (discovery to even ones): every data
        # packet is counted, then PCT % are dropped and counted again.
        ip netns exec "$ns" nft add rule inet auv_loss out udp dport and 1 == 1 counter
        ip netns exec "$ns" nft add rule inet auv_loss out udp dport and 1 == 1 numgen random mod 100 "<" "$loss" counter drop
    fi
done
dropping=
[[ $loss == 0 ]] || dropping=", $loss % of DDS data packets dropped"
echo "$script: learner at 198.18.0.1, $workers worker host(s) at 198.18.0.2-$((workers + 1)), $envs environment(s) each$dropping" >&2

on() {
    local ns=$1; shift
    ip netns exec "$ns" env ROS_DOMAIN_ID="$domain" ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET "$@"
}
learner_args=(train --learner --config "$config" --out "$out/learner" "${eval[@]}")
[[ -z $total ]] || learner_args+=(--total-steps "$total")
[[ -z $seed ]] || learner_args+=(--seed "$seed")
on "${hosts[0]}" "$bin/ppo_train" "${learner_args[@]}" > "$out/learner.log" 2>&1 &
learner=$!
pids+=("$learner")
worker_pids=()
for i in $(seq 1 "$workers"); do
    on "${hosts[$i]}" "$bin/rollout_worker" --config "$config" --envs "$envs" --ahead "$ahead" \
        --out "$out/worker$i" --ros-args -r __node:="worker$i" > "$out/worker$i.log" 2>&1 &
    pids+=($!)
    worker_pids+=($!)
done
status=0
wait "$learner" || status=$?
if [[ $status != 0 ]]; then
    echo "$script: the learner failed (exit $status); its log:" >&2
    tail -30 "$out/learner.log" >&2
    exit "$status"
fi
for p in "${worker_pids[@]}"; do
    wait "$p" || { echo "$script: a worker failed; see $out/worker*.log" >&2; status=1; }
done
grep -E '^learner: ' "$out/learner.log" || true
for i in $(seq 1 "$workers"); do
    echo "worker$i: $(grep -o 'stopping after.*' "$out/worker$i.log" | tail -1)"
done
grep -E 'episodes from seed' "$out/learner.log" || true
if [[ $loss != 0 ]]; then
    sent=0 dropped=0
    for ns in "${hosts[@]}"; do
        counts=($(ip netns exec "$ns" nft list chain inet auv_loss out | grep -o 'packets [0-9]*' | cut -d' ' -f2))
        sent=$((sent + ${counts[0]:-0})) dropped=$((dropped + ${counts[1]:-0}))
    done
    echo "lossy links: nftables dropped $dropped of $sent DDS data packets ($(( sent > 0 ? 100 * dropped / sent : 0 )) %)"
fi
exit "$status"
