#!/usr/bin/env python3
"""OpenCV reference for the Hough reward extraction, and its single-thread timer.

Runs grey -> GaussianBlur -> Canny -> HoughLines on every frame of a folder, the same
chain as the reward node's centre-line extractor, and writes what OpenCV found (edge
pixel count, lines in vote order, optionally the edge maps) and how long each stage
took, so the Rust side can be checked against it and benchmarked beside it.

Usage:
    hough_opencv.py --frames DIR --params JSON|@FILE --repeat N --out OUT.json
                    [--edges-out DIR]

DIR holds .png frames (colour, read as BGR and turned grey with COLOR_BGR2GRAY) and/or
.pgm frames (8-bit grey, used as they are), processed in name order. Params (every key
optional, defaults shown):
    {"blur_ksize": 5, "blur_sigma": 0.0, "canny_low": 50, "canny_high": 150,
     "l2_gradient": false, "hough_rho": 1.0, "hough_theta_deg": 1.0,
     "hough_threshold": 60, "max_lines": 50}
Each frame runs 3 warm-ups then N timed repetitions; each stage's per-frame median is
kept, and each image size reports the median over its frames of those medians, in
microseconds. OpenCV runs on one thread (checked: "threads" in the output).
"""
import os

# One thread, before cv2 is loaded (OpenCV's own pool, and OpenMP/TBB if the build
# has them); cv2.setNumThreads(1) below as well.
os.environ["OPENCV_FOR_THREADS_NUM"] = "1"
os.environ["OMP_NUM_THREADS"] = "1"
os.environ["OPENBLAS_NUM_THREADS"] = "1"
os.environ["OPENCV_OPENCL_RUNTIME"] = "disabled"

import argparse  # noqa: E402
import gc  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

DEFAULTS = {
    "blur_ksize": 5,
    "blur_sigma": 0.0,
    "canny_low": 50,
    "canny_high": 150,
    "l2_gradient": False,
    "hough_rho": 1.0,
    "hough_theta_deg": 1.0,
    "hough_threshold": 60,
    "max_lines": 50,
}
WARMUPS = 3
STAGES = ("grey", "blur", "canny", "hough", "total")


class Fail(Exception):
    pass


def is_num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def parse_params(text):
    src = "--params"
    if text.startswith("@"):
        src = text[1:]
        try:
            with open(src, encoding="utf-8") as f:
                text = f.read()
        except OSError as e:
            raise Fail(f"cannot read params file {src}: {e.strerror}")
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as e:
        raise Fail(f"params in {src} are not valid JSON: {e}")
    if not isinstance(raw, dict):
        raise Fail(f"params in {src} must be a JSON object")
    unknown = sorted(set(raw) - set(DEFAULTS))
    if unknown:
        raise Fail(f"unknown params in {src}: {', '.join(unknown)}; known: {', '.join(DEFAULTS)}")
    p = dict(DEFAULTS, **raw)

    def bad(key, why):
        raise Fail(f"bad param {key}={json.dumps(p[key])} in {src}: {why}")

    for k in ("blur_ksize", "hough_threshold", "max_lines"):
        if not isinstance(p[k], int) or isinstance(p[k], bool):
            bad(k, "must be an integer")
    for k in ("blur_sigma", "canny_low", "canny_high", "hough_rho", "hough_theta_deg"):
        if not is_num(p[k]):
            bad(k, "must be a finite number")
    if not isinstance(p["l2_gradient"], bool):
        bad("l2_gradient", "must be true or false")
    if p["blur_ksize"] < 0 or (p["blur_ksize"] > 0 and p["blur_ksize"] % 2 == 0):
        bad("blur_ksize", "must be odd and positive (or 0 with blur_sigma > 0)")
    if p["blur_ksize"] == 0 and p["blur_sigma"] <= 0:
        bad("blur_ksize", "0 needs blur_sigma > 0")
    if p["blur_sigma"] < 0:
        bad("blur_sigma", "must be >= 0")
    if p["canny_low"] < 0 or p["canny_high"] < 0:
        bad("canny_low", "thresholds must be >= 0")
    if p["hough_rho"] <= 0:
        bad("hough_rho", "must be > 0")
    if not 0 < p["hough_theta_deg"] <= 180:
        bad("hough_theta_deg", "must be in (0, 180]")
    if p["hough_threshold"] <= 0:
        bad("hough_threshold", "must be > 0")
    if p["max_lines"] < 0:
        bad("max_lines", "must be >= 0")
    return p


def list_frames(folder):
    if not os.path.isdir(folder):
        raise Fail(f"frames folder {folder} does not exist or is not a folder")
    names = sorted(n for n in os.listdir(folder) if n.lower().endswith((".png", ".pgm")))
    if not names:
        raise Fail(f"frames folder {folder} holds no .png or .pgm files")
    return names


def load(path):
    """Returns (image, is_colour): BGR uint8 for .png, grey uint8 for .pgm."""
    if not os.path.isfile(path) or not os.access(path, os.R_OK):
        raise Fail(f"cannot read image {path}: no such readable file")
    colour = path.lower().endswith(".png")
    img = cv2.imread(path, cv2.IMREAD_COLOR if colour else cv2.IMREAD_UNCHANGED)
    if img is None:
        raise Fail(f"cannot decode image {path} (not a valid {'PNG' if colour else 'PGM'})")
    if img.dtype != np.uint8:
        raise Fail(f"image {path} is {img.dtype}, expected 8 bits per channel")
    if not colour and img.ndim != 2:
        raise Fail(f"image {path} is not a single-channel grey PGM (shape {img.shape})")
    if img.shape[0] == 0 or img.shape[1] == 0:
        raise Fail(f"image {path} is empty")
    return np.ascontiguousarray(img), colour


def run_once(img, colour, p, grey, blurred, edges):
    """One pass of the chain into the preallocated buffers; returns (times_ns, lines)."""
    ks = (p["blur_ksize"], p["blur_ksize"])
    sigma = float(p["blur_sigma"])
    lo, hi = float(p["canny_low"]), float(p["canny_high"])
    l2 = p["l2_gradient"]
    rho = float(p["hough_rho"])
    theta = p["hough_theta_deg"] * math.pi / 180.0
    thr = p["hough_threshold"]
    pc = time.perf_counter_ns
    t0 = pc()
    if colour:
        cv2.cvtColor(img, cv2.COLOR_BGR2GRAY, dst=grey)
        src = grey
    else:
        src = img
    t1 = pc()
    cv2.GaussianBlur(src, ks, sigma, dst=blurred, sigmaY=sigma,
                     borderType=cv2.BORDER_DEFAULT)
    t2 = pc()
    cv2.Canny(blurred, lo, hi, edges=edges, apertureSize=3, L2gradient=l2)
    t3 = pc()
    lines = cv2.HoughLines(edges, rho, theta, thr)
    t4 = pc()
    return (t1 - t0 if colour else None, t2 - t1, t3 - t2, t4 - t3, t4 - t0), lines


def call_overhead_us(reps=20000):
    """Median cost of a trivial OpenCV call from Python (1x1 absdiff into a given dst)."""
    a = np.zeros((1, 1), np.uint8)
    b = np.ones((1, 1), np.uint8)
    d = np.empty((1, 1), np.uint8)
    pc = time.perf_counter_ns
    for _ in range(1000):
        cv2.absdiff(a, b, dst=d)
    samples = []
    for _ in range(reps):
        t0 = pc()
        cv2.absdiff(a, b, dst=d)
        samples.append(pc() - t0)
    empty = []
    for _ in range(reps):  # the timer's own cost, for reference
        t0 = pc()
        empty.append(pc() - t0)
    return statistics.median(samples) / 1000.0, statistics.median(empty) / 1000.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", required=True, help="folder of .png (colour) / .pgm (grey) frames")
    ap.add_argument("--params", default="{}", help="JSON object, or @file holding one")
    ap.add_argument("--repeat", type=int, default=20, help="timed repetitions per frame")
    ap.add_argument("--out", required=True, help="JSON report to write")
    ap.add_argument("--edges-out", help="folder to write each Canny edge map as PGM")
    a = ap.parse_args(argv)
    try:
        if a.repeat < 1:
            raise Fail(f"--repeat must be >= 1, got {a.repeat}")
        p = parse_params(a.params)
        names = list_frames(a.frames)
        if a.edges_out:
            os.makedirs(a.edges_out, exist_ok=True)

        cv2.setNumThreads(1)
        cv2.ocl.setUseOpenCL(False)
        threads = cv2.getNumThreads()
        if threads != 1:
            raise Fail(f"OpenCV still uses {threads} threads after setNumThreads(1)")
        overhead, timer = call_overhead_us()

        per_size = {}  # "WxH" -> {stage: [per-frame medians]}
        frames = []
        for name in names:
            path = os.path.join(a.frames, name)
            img, colour = load(path)
            h, w = img.shape[:2]
            grey = np.empty((h, w), np.uint8)
            blurred = np.empty((h, w), np.uint8)
            edges = np.empty((h, w), np.uint8)
            try:
                for _ in range(WARMUPS):
                    run_once(img, colour, p, grey, blurred, edges)
                samples = {s: [] for s in STAGES}
                gc.disable()
                try:
                    for _ in range(a.repeat):
                        times, lines = run_once(img, colour, p, grey, blurred, edges)
                        for s, t in zip(STAGES, times):
                            if t is not None:
                                samples[s].append(t)
                finally:
                    gc.enable()
                # Votes are not returned by HoughLines; the accumulator variant is the
                # same code path with votes kept, run once outside the timing.
                with_votes = cv2.HoughLinesWithAccumulator(
                    edges, float(p["hough_rho"]), p["hough_theta_deg"] * math.pi / 180.0,
                    p["hough_threshold"])
            except cv2.error as e:
                raise Fail(f"OpenCV failed on {path}: {str(e).strip()}")
            lines = np.zeros((0, 2)) if lines is None else lines.reshape(-1, 2)
            wv = np.zeros((0, 3)) if with_votes is None else with_votes.reshape(-1, 3)
            if not np.array_equal(wv[:, :2].astype(np.float32), lines.astype(np.float32)):
                print(f"hough_opencv: warning: {name}: HoughLinesWithAccumulator "
                      "disagrees with HoughLines", file=sys.stderr)
            key = f"{w}x{h}"
            acc = per_size.setdefault(key, {s: [] for s in STAGES})
            for s in STAGES:
                if samples[s]:
                    acc[s].append(statistics.median(samples[s]))
            n = p["max_lines"]
            frames.append({
                "name": name,
                "width": int(w),
                "height": int(h),
                "colour": colour,
                "edge_pixels": int(cv2.countNonZero(edges)),
                "lines_total": int(len(lines)),
                "lines": [[float(r), float(t)] for r, t in lines[:n]],
                "votes": [int(v) for v in wv[:n, 2]],
            })
            if a.edges_out:
                base = os.path.splitext(name)[0] + ".pgm"
                out = os.path.join(a.edges_out, base)
                if not cv2.imwrite(out, edges, [cv2.IMWRITE_PXM_BINARY, 1]):
                    raise Fail(f"cannot write edge map {out}")

        sizes = {}
        for key, acc in per_size.items():
            entry = {"frames": sum(1 for f in frames if f"{f['width']}x{f['height']}" == key)}
            for s in STAGES:
                entry[f"{s}_us"] = (round(statistics.median(acc[s]) / 1000.0, 3)
                                    if acc[s] else None)
            sizes[key] = entry
        report = {
            "opencv_version": cv2.__version__,
            "numpy_version": np.__version__,
            "threads": threads,
            "call_overhead_us": round(overhead, 3),
            "timer_overhead_us": round(timer, 3),
            "repeat": a.repeat,
            "warmups": WARMUPS,
            "params": p,
            "sizes": sizes,
            "frames": frames,
        }
        try:
            with open(a.out, "w", encoding="utf-8") as f:
                json.dump(report, f, indent=1)
                f.write("\n")
        except OSError as e:
            raise Fail(f"cannot write report {a.out}: {e.strerror}")
    except Fail as e:
        print(f"hough_opencv: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
