#!/usr/bin/env python3
"""onnxruntime latency of one policy model, single-threaded, the reference the policy
node's tract latency is compared with.

Usage:
    bench_policy_ort.py MODEL.onnx [--runs N] [--warmup N] [--json]

One session (CPU, intra_op_num_threads=1, inter_op_num_threads=1, sequential
execution, graph optimisation level ALL) is fed random inputs of the model's declared
shapes (symbolic dimensions taken as 1); a recurrent model (an input X_in with an
output X_out, e.g. h_in/h_out) gets each run's X_out back as the next run's X_in, as
the policy node does. After the warm-up runs, N session.run calls are timed one by one
with perf_counter_ns. The same is done for a trivial 1-op model (Identity on [1,1]),
whose median is reported as "call_overhead_us": the part of each number that is the
Python binding and session.run's fixed cost, not the model.

Prints {"model", "runs", "warmup", "median_us", "p90_us", "min_us", "mean_us",
"call_overhead_us", "onnxruntime", "threads": 1} as one JSON line with --json, a short
human-readable line otherwise. Exit 2 on bad arguments or a model it cannot run.
"""
import os

# One thread everywhere, before onnxruntime (and numpy's BLAS) are loaded.
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["OPENBLAS_NUM_THREADS"] = "1"

import argparse  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import onnxruntime as ort  # noqa: E402

THREADS = 1
DTYPES = {
    "tensor(float)": np.float32,
    "tensor(double)": np.float64,
    "tensor(float16)": np.float16,
    "tensor(int64)": np.int64,
    "tensor(int32)": np.int32,
    "tensor(bool)": np.bool_,
}


class Fail(Exception):
    pass


def session(model):
    so = ort.SessionOptions()
    so.intra_op_num_threads = THREADS
    so.inter_op_num_threads = THREADS
    so.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    so.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(model, so, providers=["CPUExecutionProvider"])


def random_feeds(sess, rng):
    feeds = {}
    for i in sess.get_inputs():
        dtype = DTYPES.get(i.type)
        if dtype is None:
            raise Fail(f"input {i.name} has type {i.type}, which this benchmark cannot make")
        shape = [d if isinstance(d, int) and d > 0 else 1 for d in i.shape]
        if np.issubdtype(dtype, np.floating):
            feeds[i.name] = rng.uniform(-1.0, 1.0, shape).astype(dtype)
        elif dtype is np.bool_:
            feeds[i.name] = rng.random(shape) < 0.5
        else:
            feeds[i.name] = np.zeros(shape, dtype)
    return feeds


def recurrent_pairs(sess):
    """(output index, input name) for each X_out that has an X_in to go back into."""
    inputs = {i.name for i in sess.get_inputs()}
    pairs = []
    for k, o in enumerate(sess.get_outputs()):
        if o.name.endswith("_out") and o.name[:-4] + "_in" in inputs:
            pairs.append((k, o.name[:-4] + "_in"))
    return pairs


def time_runs(sess, feeds, runs, warmup, pairs):
    names = [o.name for o in sess.get_outputs()]
    run = sess.run
    pc = time.perf_counter_ns
    samples = []
    for k in range(warmup + runs):
        t0 = pc()
        outs = run(names, feeds)
        t1 = pc()
        for slot, name in pairs:
            feeds[name] = outs[slot]
        if k >= warmup:
            samples.append(t1 - t0)
    return samples


def identity_model():
    from onnx import TensorProto, helper  # only needed here

    x = helper.make_tensor_value_info("x", TensorProto.FLOAT, [1, 1])
    y = helper.make_tensor_value_info("y", TensorProto.FLOAT, [1, 1])
    graph = helper.make_graph([helper.make_node("Identity", ["x"], ["y"])], "identity",
                              [x], [y])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)],
                              ir_version=8)
    return model.SerializeToString()


def percentile(sorted_ns, q):
    """Nearest-rank percentile of sorted samples."""
    k = max(0, min(len(sorted_ns) - 1, int(round(q * len(sorted_ns) + 0.5)) - 1))
    return sorted_ns[k]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model", metavar="MODEL.onnx", help="ONNX model to time")
    ap.add_argument("--runs", type=int, default=1000, help="timed runs (default 1000)")
    ap.add_argument("--warmup", type=int, default=50, help="untimed runs first (default 50)")
    ap.add_argument("--json", action="store_true", help="print one JSON line")
    a = ap.parse_args(argv)
    try:
        if a.runs < 1:
            raise Fail(f"--runs must be >= 1, got {a.runs}")
        if a.warmup < 0:
            raise Fail(f"--warmup must be >= 0, got {a.warmup}")
        if not os.path.isfile(a.model):
            raise Fail(f"model {a.model} does not exist or is not a file")
        try:
            sess = session(a.model)
        except Exception as e:  # onnxruntime raises its own exception kinds
            raise Fail(f"onnxruntime cannot load {a.model}: {str(e).strip()}")
        rng = np.random.default_rng(0)
        feeds = random_feeds(sess, rng)
        pairs = recurrent_pairs(sess)
        trivial = session(identity_model())
        trivial_feeds = {"x": np.zeros((1, 1), np.float32)}

        gc.collect()
        gc.disable()
        try:
            try:
                samples = sorted(time_runs(sess, feeds, a.runs, a.warmup, pairs))
            except Exception as e:
                raise Fail(f"onnxruntime fails to run {a.model}: {str(e).strip()}")
            overhead = sorted(time_runs(trivial, trivial_feeds, a.runs, a.warmup, []))
        finally:
            gc.enable()

        us = lambda ns: round(ns / 1000.0, 3)  # noqa: E731
        report = {
            "model": os.path.basename(a.model),
            "runs": a.runs,
            "warmup": a.warmup,
            "median_us": us(statistics.median(samples)),
            "p90_us": us(percentile(samples, 0.9)),
            "min_us": us(samples[0]),
            "mean_us": us(statistics.fmean(samples)),
            "call_overhead_us": us(statistics.median(overhead)),
            "recurrent": [name for _, name in pairs],
            "onnxruntime": ort.__version__,
            "threads": THREADS,
        }
        if a.json:
            print(json.dumps(report))
        else:
            print(f"{report['model']}: median {report['median_us']} us, p90 "
                  f"{report['p90_us']} us, min {report['min_us']} us over {a.runs} runs "
                  f"(call overhead {report['call_overhead_us']} us; onnxruntime "
                  f"{report['onnxruntime']}, {THREADS} thread"
                  + (f"; state fed back: {', '.join(report['recurrent'])}" if pairs else "")
                  + ")")
    except Fail as e:
        print(f"bench_policy_ort: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
