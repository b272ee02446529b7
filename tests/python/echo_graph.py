#!/usr/bin/env python3
"""rclpy as a ROS user's `ros2 topic echo` of a whole running graph (tests/tests/echo_graph.rs
starts it with the test venv, where build_overlay.sh built auv_msgs and cola2_msgs).

  echo_graph.py SECONDS OUT.json [TOPIC...]

For SECONDS (0: until SIGINT or SIGTERM) it subscribes to every topic that appears (or
only the TOPICs named) whose type rclpy can import (our own and COLA2's included), with the reliability its publishers offer, and writes each
topic's type and messages, in arrival order, as plain values: a non-finite float as the
string "NaN", "inf" or "-inf", a uint8 array longer than 64 as its length, sum and
position-weighted sum (as the Rust side of the test reduces them), so the test compares
them with what bag_record recorded from the same publishers.
"""
import json
import math
import signal
import sys
import time

import numpy as np
import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from gen_cdr_goldens import message_class

LONG = 64


def plain(v):
    if hasattr(v, "get_fields_and_field_types"):
        return {f: plain(getattr(v, f)) for f in v.get_fields_and_field_types()}
    if isinstance(v, (bytes, bytearray)) or getattr(v, "typecode", None) == "B":
        b = np.frombuffer(bytes(v), dtype=np.uint8).astype(np.uint64)
        if len(b) <= LONG:
            return [int(x) for x in b]
        weights = np.arange(len(b), dtype=np.uint64) % 65521 + 1
        return {"len": len(b), "sum": int(b.sum()), "weighted": int((b * weights).sum())}
    if isinstance(v, str):
        return v
    if hasattr(v, "__len__"):
        return [plain(x) for x in v]
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return "NaN" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return v


def main():
    seconds, out, only = float(sys.argv[1]), sys.argv[2], set(sys.argv[3:])
    stop = []
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stop.append(True))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("echo_graph")
    topics = {}
    subs = []
    end = time.time() + seconds if seconds > 0 else math.inf
    while time.time() < end and not stop:
        for name, types in node.get_topic_names_and_types():
            if name in topics or name.startswith("/rosout") or name.startswith("/parameter_events"):
                continue
            if only and name not in only:
                continue
            try:
                cls = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                continue
            pubs = node.get_publishers_info_by_topic(name)
            if not pubs:
                continue
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
            qos = QoSProfile(depth=1000, history=HistoryPolicy.KEEP_LAST,
                             reliability=ReliabilityPolicy.RELIABLE if reliable
                             else ReliabilityPolicy.BEST_EFFORT)
            topics[name] = {"type": types[0], "messages": []}
            got = topics[name]["messages"]
            subs.append(node.create_subscription(cls, name, lambda m, got=got: got.append(plain(m)), qos))
        rclpy.spin_once(node, timeout_sec=0.05)
    with open(out, "w") as f:
        json.dump(topics, f)
    print(json.dumps({t: len(v["messages"]) for t, v in topics.items()}))
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
