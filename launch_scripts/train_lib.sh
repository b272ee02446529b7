# Shared by train_obstacle.sh and train_pipeline.sh (sourced): build ppo_train, train a
# config and ship its outputs into nodes/policy/models/, merge evaluations into one file.
repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
models=nodes/policy/models
train_bin=${CARGO_TARGET_DIR:-$repo/target}/release/ppo_train

# train_and_ship NAME CONFIG RUN [ppo_train train options]: builds ppo_train, trains
# CONFIG into the folder RUN (wall time into RUN/wall.txt) and copies the model, the
# config, the curve, its metrics and the held-out evaluation to NAME.onnx, NAME.yaml,
# NAME_curve.png, NAME_metrics.csv and NAME_eval.json in nodes/policy/models/.
train_and_ship() {
    local name=$1 config=$2 run=$3 start
    shift 3
    cargo build --release -q -p auv_train --bin ppo_train
    mkdir -p "$models"
    start=$(date +%s)
    "$train_bin" train --config "$config" --out "$run" "$@"
    echo "trained in $(( $(date +%s) - start )) s wall" | tee "$run/wall.txt"
    cp "$run/model.onnx" "$models/$name.onnx"
    cp "$config" "$models/$name.yaml"
    cp "$run/curve.png" "$models/${name}_curve.png"
    cp "$run/metrics.csv" "$models/${name}_metrics.csv"
    cp "$run/eval.json" "$models/${name}_eval.json"
}

# merge_evals DEST NAME=EVAL.json...: writes DEST, one JSON object of each named
# evaluation report without its per-episode rows, and prints it.
merge_evals() {
    python3 - "$@" <<'PY'
import json, sys
dest, rows = sys.argv[1], {}
for arg in sys.argv[2:]:
    name, path = arg.split("=", 1)
    rows[name] = {k: v for k, v in json.load(open(path)).items() if k != "per_episode"}
json.dump(rows, open(dest, "w"), indent=2)
print(json.dumps(rows, indent=2))
PY
}
