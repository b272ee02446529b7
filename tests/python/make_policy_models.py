#!/usr/bin/env python3
"""Writes the policy node's test models (ONNX, model contract 1) and their
onnxruntime reference outputs.

Usage:
    make_policy_models.py OUT_DIR [--seed S]

Good models (opset 17, IR version 8, float32, batch 1, fixed shapes, seeded weights
scaled by 1/sqrt(fan_in) (tanh) or sqrt(2/fan_in) (relu) so activations stay O(1)):
    obstacle_mlp.onnx       obstacle-avoidance actor-critic, shared encoders (Fig. 2)
        in:  sensor [1,5], motion [1,9]
        out: action_mean [1,3], action_log_std [1,3], value [1,1]
    pipeline_cnn_lstm.onnx  pipeline-following visuomotor policy, DQN CNN + LSTM 64 (Fig. 7)
        in:  sensor [1,1,84,84], motion [1,5], h_in [1,1,64], c_in [1,1,64]
        out: action_mean [1,2], action_log_std [1,2], value [1,1], h_out [1,1,64],
             c_out [1,1,64]
    pipeline_cnn_lstm_centre_line.onnx
                            the same with the centre-line input: motion [1,10] and
                            auv.encoder.centre_line (Canny 10 and 30, the rest
                            reward_node's defaults)
    obstacle_mlp_v2.onnx    obstacle_mlp with seed+1 weights, model_version test-<seed+1>
                            (hot reload)
    obstacle_mlp_lstm.onnx  obstacle actor-critic with memory: sonar encoder, LSTM 16,
                            motion encoder, shared layer (the contract's recurrent
                            obstacle model: h_in present)
        in:  sensor [1,5], motion [1,9], h_in [1,1,16], c_in [1,1,16]
        out: action_mean [1,3], action_log_std [1,3], value [1,1], h_out [1,1,16],
             c_out [1,1,16]
Broken variants (contract tests): bad_input_name.onnx (sensor renamed ranges),
bad_shape.onnx (sensor [1,7]), missing_metadata.onnx (no auv.action),
bad_metadata.onnx (auv.normalization not JSON), truncated.onnx (first half of
obstacle_mlp.onnx's bytes).

Metadata (metadata_props): auv.contract "1", auv.task, auv.model_version
"test-<seed>", and JSON strings auv.encoder, auv.normalization, auv.action.

reference.json: {"<model>.onnx": {"steps": [{"inputs": {name: {"shape", "data"}},
"outputs": {name: {"shape", "data"}}}, ...]}} for each good model; data are flat
row-major lists of the float32 values. The recurrent models have two steps, the second
fed with the first one's h_out/c_out (same sensor and motion), so the recurrent state
is checked to be carried. Inputs are given to the model as they are (already
normalised: the contract's normalisation is the node's job, before the model).

Same seed, same bytes. Exit 0 when written and checked, 2 on bad arguments or a
failed check.
"""
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402
import onnx  # noqa: E402
import onnxruntime as ort  # noqa: E402
from onnx import TensorProto, helper, numpy_helper  # noqa: E402

OPSET = 17
IR_VERSION = 8  # the IR version that goes with opset 17 (onnx 1.12)
PRODUCER = "auv make_policy_models.py"
LOG_STD_OBSTACLE = [-0.5, -0.7, -0.9]
LOG_STD_PIPELINE = [-0.5, -0.7]
HIDDEN = 64
OBSTACLE_LSTM = 16


class Fail(Exception):
    pass


def meta_json(value):
    return json.dumps(value)


class Builder:
    """Collects nodes and initializers of one graph."""

    def __init__(self, rng):
        self.rng = rng
        self.nodes = []
        self.inits = []

    def const(self, name, array):
        self.inits.append(numpy_helper.from_array(np.asarray(array), name))
        return name

    def weight(self, name, shape, fan_in, gain=1.0):
        w = self.rng.standard_normal(shape) * (gain / np.sqrt(fan_in))
        return self.const(name, w.astype(np.float32))

    def bias(self, name, n):
        return self.const(name, (0.01 * self.rng.standard_normal(n)).astype(np.float32))

    def node(self, op, inputs, outputs, name, **attrs):
        self.nodes.append(helper.make_node(op, inputs, outputs, name=name, **attrs))
        return outputs[0]

    def gemm(self, x, name, n_in, n_out, act=None):
        gain = np.sqrt(2.0) if act == "Relu" else 1.0
        w = self.weight(f"{name}.weight", (n_out, n_in), n_in, gain)
        b = self.bias(f"{name}.bias", n_out)
        y = self.node("Gemm", [x, w, b], [f"{name}.out"], name, transB=1)
        if act:
            y = self.node(act, [y], [f"{name}.{act.lower()}"], f"{name}.{act.lower()}")
        return y

    def conv(self, x, name, c_in, c_out, k, s):
        fan_in = c_in * k * k
        w = self.weight(f"{name}.weight", (c_out, c_in, k, k), fan_in, np.sqrt(2.0))
        b = self.bias(f"{name}.bias", c_out)
        y = self.node("Conv", [x, w, b], [f"{name}.out"], name,
                      kernel_shape=[k, k], strides=[s, s])
        return self.node("Relu", [y], [f"{name}.relu"], f"{name}.relu")

    def log_std(self, values):
        c = self.const("log_std", np.array([values], np.float32))
        return self.node("Identity", [c], ["action_log_std"], "log_std.identity")


def tensor_info(name, shape):
    return helper.make_tensor_value_info(name, TensorProto.FLOAT, shape)


def finish(b, graph_name, inputs, outputs, metadata):
    graph = helper.make_graph(b.nodes, graph_name, [tensor_info(*i) for i in inputs],
                              [tensor_info(*o) for o in outputs], initializer=b.inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)],
                              producer_name=PRODUCER, ir_version=IR_VERSION)
    helper.set_model_props(model, metadata)
    return model


def norm_stats(rng, n, mean, std):
    m = mean + 0.05 * rng.standard_normal(n)
    s = std * (1.0 + 0.2 * (rng.random(n) - 0.5))
    return [round(float(v), 4) for v in m], [round(float(v), 4) for v in s]


def obstacle_model(seed, sensor_len=5, sensor_name="sensor"):
    rng = np.random.default_rng(seed)
    b = Builder(rng)
    s = b.gemm(sensor_name, "sensor_enc", sensor_len, 64, "Tanh")
    m = b.gemm("motion", "motion_enc", 9, 64, "Tanh")
    cat = b.node("Concat", [s, m], ["features"], "concat", axis=1)
    h = b.gemm(cat, "shared", 128, 64, "Tanh")
    b.node("Gemm", [h, b.weight("actor.weight", (3, 64), 64), b.bias("actor.bias", 3)],
           ["action_mean"], "actor", transB=1)
    b.log_std(LOG_STD_OBSTACLE)
    b.node("Gemm", [h, b.weight("critic.weight", (1, 64), 64), b.bias("critic.bias", 1)],
           ["value"], "critic", transB=1)
    nrng = np.random.default_rng([seed, 1])
    sm, ss = norm_stats(nrng, 5, 0.5, 0.3)
    mm, ms = norm_stats(nrng, 9, 0.0, 1.0)
    metadata = {
        "auv.contract": "1",
        "auv.task": "obstacle",
        "auv.model_version": f"test-{seed}",
        "auv.encoder": meta_json({"beams": 5, "range_max_m": 10.0, "waypoints": 4}),
        "auv.normalization": meta_json({"clip": 5.0, "sensor": {"mean": sm, "std": ss},
                                        "motion": {"mean": mm, "std": ms}}),
        "auv.action": meta_json({"names": ["surge", "sway", "yaw"],
                                 "thrusters": [[0.5, 0, -0.5], [0.5, 0, 0.5], [0, 0, 0],
                                               [0, 0, 0], [0, 1, 0]]}),
    }
    return finish(b, "obstacle_mlp",
                  [(sensor_name, [1, sensor_len]), ("motion", [1, 9])],
                  [("action_mean", [1, 3]), ("action_log_std", [1, 3]), ("value", [1, 1])],
                  metadata)


def lstm_step(b, rng, x, n_in, hidden):
    """One LSTM step on the [1, n_in] features x from h_in/c_in to h_out/c_out; returns
    h_out as [1, hidden]."""
    seq = b.node("Reshape", [x, b.const("lstm.in_shape", np.array([1, 1, n_in], np.int64))],
                 ["lstm.x"], "lstm.reshape_in")
    k = 1.0 / np.sqrt(hidden)
    w = b.const("lstm.W", (rng.standard_normal((1, 4 * hidden, n_in)) / np.sqrt(n_in))
                .astype(np.float32))
    r = b.const("lstm.R", (rng.standard_normal((1, 4 * hidden, hidden)) * k).astype(np.float32))
    bias = b.const("lstm.B", (0.01 * rng.standard_normal((1, 8 * hidden))).astype(np.float32))
    # Y (the whole sequence) is left out: only the last state is used.
    b.node("LSTM", [seq, w, r, bias, "", "h_in", "c_in"], ["", "h_out", "c_out"], "lstm",
           hidden_size=hidden, direction="forward")
    return b.node("Reshape", ["h_out", b.const("lstm.out_shape",
                                               np.array([1, hidden], np.int64))],
                  ["lstm.feature"], "lstm.reshape_out")


def obstacle_lstm_model(seed):
    rng = np.random.default_rng([seed, 4])
    b = Builder(rng)
    s = b.gemm("sensor", "sensor_enc", 5, 32, "Relu")
    mem = lstm_step(b, rng, s, 32, OBSTACLE_LSTM)
    m = b.gemm("motion", "motion_enc", 9, 32, "Tanh")
    cat = b.node("Concat", [s, mem, m], ["features"], "concat", axis=1)
    h = b.gemm(cat, "shared", 64 + OBSTACLE_LSTM, 64, "Relu")
    b.node("Gemm", [h, b.weight("actor.weight", (3, 64), 64), b.bias("actor.bias", 3)],
           ["action_mean"], "actor", transB=1)
    b.log_std(LOG_STD_OBSTACLE)
    b.node("Gemm", [h, b.weight("critic.weight", (1, 64), 64), b.bias("critic.bias", 1)],
           ["value"], "critic", transB=1)
    metadata = dict((p.key, p.value) for p in obstacle_model(seed).metadata_props)
    state = lambda name: (name, [1, 1, OBSTACLE_LSTM])  # noqa: E731
    return finish(b, "obstacle_mlp_lstm",
                  [("sensor", [1, 5]), ("motion", [1, 9]), state("h_in"), state("c_in")],
                  [("action_mean", [1, 3]), ("action_log_std", [1, 3]), ("value", [1, 1]),
                   state("h_out"), state("c_out")],
                  metadata)


def pipeline_model(seed, centre_line=False):
    """The paper's CNN-LSTM; with centre_line, five more motion inputs (the pipe's
    centre line the extraction finds) and the extraction's parameters in the encoder."""
    motion_len = 10 if centre_line else 5
    rng = np.random.default_rng([seed, 2])
    b = Builder(rng)
    x = b.conv("sensor", "conv1", 1, 32, 8, 4)     # [1,32,20,20]
    x = b.conv(x, "conv2", 32, 64, 4, 2)           # [1,64,9,9]
    x = b.conv(x, "conv3", 64, 64, 3, 1)           # [1,64,7,7]
    x = b.node("Flatten", [x], ["cnn.flat"], "cnn.flatten", axis=1)  # [1,3136]
    f = b.gemm(x, "cnn.fc", 3136, 512, "Relu")     # [1,512]
    lf = lstm_step(b, rng, f, 512, HIDDEN)
    m = b.gemm("motion", "motion_enc", motion_len, 64, "Relu")
    cat = b.node("Concat", [f, lf, m], ["features"], "concat", axis=1)  # [1,640]
    h = b.gemm(cat, "shared", 640, 256, "Relu")
    b.node("Gemm", [h, b.weight("actor.weight", (2, 256), 256), b.bias("actor.bias", 2)],
           ["action_mean"], "actor", transB=1)
    b.log_std(LOG_STD_PIPELINE)
    b.node("Gemm", [h, b.weight("critic.weight", (1, 256), 256), b.bias("critic.bias", 1)],
           ["value"], "critic", transB=1)
    nrng = np.random.default_rng([seed, 3])
    mm, ms = norm_stats(nrng, motion_len, 0.0, 1.0)
    encoder = {"width": 84, "height": 84, "grey_weights": [0.299, 0.587, 0.114]}
    if centre_line:
        # Parameters left out take reward_node's defaults.
        encoder["centre_line"] = {"canny_low": 10.0, "canny_high": 30.0}
    metadata = {
        "auv.contract": "1",
        "auv.task": "pipeline",
        "auv.model_version": f"test-{seed}",
        "auv.encoder": meta_json(encoder),
        "auv.normalization": meta_json({"clip": 5.0,
                                        "sensor": {"mean": [0.5], "std": [0.25]},
                                        "motion": {"mean": mm, "std": ms}}),
        "auv.action": meta_json({"names": ["surge", "yaw"],
                                 "thrusters": [[0.5, -0.5], [0.5, 0.5], [0, 0], [0, 0],
                                               [0, 0]]}),
    }
    return finish(b, "pipeline_cnn_lstm",
                  [("sensor", [1, 1, 84, 84]), ("motion", [1, motion_len]),
                   ("h_in", [1, 1, HIDDEN]),
                   ("c_in", [1, 1, HIDDEN])],
                  [("action_mean", [1, 2]), ("action_log_std", [1, 2]), ("value", [1, 1]),
                   ("h_out", [1, 1, HIDDEN]), ("c_out", [1, 1, HIDDEN])],
                  metadata)


def set_meta(model, key, value):
    """Replaces (value is a str) or removes (value is None) one metadata entry."""
    props = [(p.key, p.value) for p in model.metadata_props if p.key != key]
    if value is not None:
        props.append((key, value))
    del model.metadata_props[:]
    helper.set_model_props(model, dict(props))


def rename_input(model, old, new):
    for i in model.graph.input:
        if i.name == old:
            i.name = new
    for n in model.graph.node:
        for j, name in enumerate(n.input):
            if name == old:
                n.input[j] = new


def session(path):
    so = ort.SessionOptions()
    so.intra_op_num_threads = 1
    so.inter_op_num_threads = 1
    so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    return ort.InferenceSession(path, so, providers=["CPUExecutionProvider"])


def check(path, model):
    """onnx.checker (full, with strict shape inference) and an onnxruntime load whose
    declared inputs/outputs must match the graph's."""
    try:
        onnx.checker.check_model(path, full_check=True)
    except Exception as e:  # checker raises several kinds
        raise Fail(f"onnx.checker rejects {path}: {e}")
    inferred = onnx.shape_inference.infer_shapes(model, strict_mode=True)
    for o in inferred.graph.output:
        want = [d.dim_value for d in o.type.tensor_type.shape.dim]
        got = next((vi for vi in inferred.graph.value_info if vi.name == o.name), None)
        if got is not None:
            dims = [d.dim_value for d in got.type.tensor_type.shape.dim]
            if dims != want:
                raise Fail(f"{path}: output {o.name} infers to {dims}, declared {want}")
    sess = session(path)
    names_in = [(i.name, i.shape) for i in sess.get_inputs()]
    want_in = [(i.name, [d.dim_value for d in i.type.tensor_type.shape.dim])
               for i in model.graph.input]
    names_out = [o.name for o in sess.get_outputs()]
    if names_in != want_in or names_out != [o.name for o in model.graph.output]:
        raise Fail(f"{path}: onnxruntime sees inputs {names_in} outputs {names_out}")
    return sess


def flat(a):
    a = np.asarray(a, np.float32)
    return {"shape": list(a.shape), "data": [float(v) for v in a.ravel()]}


def run_step(sess, feeds):
    names = [o.name for o in sess.get_outputs()]
    outs = sess.run(names, feeds)
    for n, o in zip(names, outs):
        if o.dtype != np.float32 or not np.all(np.isfinite(o)):
            raise Fail(f"output {n} is {o.dtype} or not finite")
    return {"inputs": {k: flat(v) for k, v in feeds.items()},
            "outputs": {n: flat(o) for n, o in zip(names, outs)}}, dict(zip(names, outs))


def obstacle_inputs():
    sensor = np.linspace(0.1, 0.9, 5, dtype=np.float32).reshape(1, 5)
    heading = 0.5
    motion = np.array([[0.3, -0.1, 0.05, np.cos(heading), np.sin(heading), 0, 1, 0, 0]],
                      np.float32)
    return {"sensor": sensor, "motion": motion}


def lstm_state(hidden):
    state = (0.1 * np.sin(np.arange(hidden))).astype(np.float32).reshape(1, 1, hidden)
    return {"h_in": state, "c_in": state.copy()}


def obstacle_lstm_inputs():
    return {**obstacle_inputs(), **lstm_state(OBSTACLE_LSTM)}


def pipeline_inputs():
    n = 84 * 84
    # A ramp (top to bottom) plus slanted stripes (61.7 periods over the flat image,
    # about 1.36 rows each), in [0,1], so that neither rows nor columns are constant.
    t = np.linspace(0.0, 1.0, n, dtype=np.float64)
    img = 0.5 * t + 0.25 * (1.0 + np.sin(2.0 * np.pi * 61.7 * t))
    sensor = np.clip(img, 0.0, 1.0).astype(np.float32).reshape(1, 1, 84, 84)
    heading = 0.5
    motion = np.array([[0.3, -0.1, 0.05, np.cos(heading), np.sin(heading)]], np.float32)
    return {"sensor": sensor, "motion": motion, **lstm_state(HIDDEN)}


def pipeline_centre_line_inputs():
    inputs = pipeline_inputs()
    line = np.array([[1.0, 0.2, 0.98, 0.1, -0.05]], np.float32)
    inputs["motion"] = np.concatenate([inputs["motion"], line], axis=1)
    return inputs


def save(model, path):
    onnx.save_model(model, path)
    return os.path.getsize(path)


def describe(model):
    ins = ", ".join(f"{i.name}{[d.dim_value for d in i.type.tensor_type.shape.dim]}"
                    for i in model.graph.input)
    outs = ", ".join(f"{o.name}{[d.dim_value for d in o.type.tensor_type.shape.dim]}"
                     for o in model.graph.output)
    return f"in: {ins}; out: {outs}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out_dir", metavar="OUT_DIR", help="folder to write the models into")
    ap.add_argument("--seed", type=int, default=0, help="weight seed (>= 0, default 0)")
    a = ap.parse_args(argv)
    try:
        if a.seed < 0:
            raise Fail(f"--seed must be >= 0, got {a.seed}")
        if os.path.exists(a.out_dir) and not os.path.isdir(a.out_dir):
            raise Fail(f"OUT_DIR {a.out_dir} exists and is not a folder")
        try:
            os.makedirs(a.out_dir, exist_ok=True)
        except OSError as e:
            raise Fail(f"cannot create OUT_DIR {a.out_dir}: {e.strerror}")
        out = lambda name: os.path.join(a.out_dir, name)  # noqa: E731
        reference = {}

        good = [("obstacle_mlp.onnx", obstacle_model(a.seed), obstacle_inputs),
                ("obstacle_mlp_v2.onnx", obstacle_model(a.seed + 1), obstacle_inputs),
                ("obstacle_mlp_lstm.onnx", obstacle_lstm_model(a.seed), obstacle_lstm_inputs),
                ("pipeline_cnn_lstm.onnx", pipeline_model(a.seed), pipeline_inputs),
                ("pipeline_cnn_lstm_centre_line.onnx", pipeline_model(a.seed, centre_line=True),
                 pipeline_centre_line_inputs)]
        for name, model, inputs in good:
            size = save(model, out(name))
            sess = check(out(name), model)
            step, outs = run_step(sess, inputs())
            steps = [step]
            if "h_in" in step["inputs"]:
                feeds = inputs()
                feeds["h_in"], feeds["c_in"] = outs["h_out"], outs["c_out"]
                step2, outs2 = run_step(sess, feeds)
                if np.allclose(outs2["action_mean"], outs["action_mean"], atol=1e-4):
                    raise Fail(f"{name}: second step's action does not depend on the state")
                steps.append(step2)
            reference[name] = {"steps": steps}
            version = dict((p.key, p.value) for p in model.metadata_props)["auv.model_version"]
            print(f"{name}: {size} bytes, opset {OPSET}, IR {IR_VERSION}, {version}, "
                  f"{describe(model)}; checker+onnxruntime ok, {len(steps)} reference step(s), "
                  f"action_mean {[round(float(v), 4) for v in outs['action_mean'].ravel()]}")

        base = obstacle_model(a.seed)
        broken = []
        m = onnx.ModelProto()
        m.CopyFrom(base)
        rename_input(m, "sensor", "ranges")
        broken.append(("bad_input_name.onnx", m, "input sensor renamed ranges"))
        broken.append(("bad_shape.onnx", obstacle_model(a.seed, sensor_len=7),
                       "sensor [1,7], Gemm 7->64"))
        m = onnx.ModelProto()
        m.CopyFrom(base)
        set_meta(m, "auv.action", None)
        broken.append(("missing_metadata.onnx", m, "no auv.action"))
        m = onnx.ModelProto()
        m.CopyFrom(base)
        set_meta(m, "auv.normalization", '{"clip": 5.0, "sensor": {"mean": [0.5, ')
        broken.append(("bad_metadata.onnx", m, "auv.normalization is not valid JSON"))
        for name, model, why in broken:
            size = save(model, out(name))
            check(out(name), model)  # the graph itself stays valid
            print(f"{name}: {size} bytes, {why} (graph valid: checker+onnxruntime ok)")

        with open(out("obstacle_mlp.onnx"), "rb") as f:
            data = f.read()
        with open(out("truncated.onnx"), "wb") as f:
            f.write(data[: len(data) // 2])
        try:
            onnx.load_model(out("truncated.onnx"))
            loads = "onnx loads it"
        except Exception:
            loads = "onnx fails to load it, as meant"
        try:
            session(out("truncated.onnx"))
            loads += "; onnxruntime loads it"
        except Exception:
            loads += "; onnxruntime fails to load it, as meant"
        print(f"truncated.onnx: {len(data) // 2} bytes, first half of obstacle_mlp.onnx ({loads})")

        with open(out("reference.json"), "w", encoding="utf-8") as f:
            json.dump(reference, f)
            f.write("\n")
        print(f"reference.json: {os.path.getsize(out('reference.json'))} bytes, onnxruntime "
              f"{ort.__version__}, onnx {onnx.__version__}, seed {a.seed}")
    except Fail as e:
        print(f"make_policy_models: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
