#!/usr/bin/env python3
"""Per-node and end-to-end latency of the closed loop, from a bag that bag_record made
of the whole graph (`obstacle_avoidance.sh --record DIR` or `pipeline_following.sh
--record DIR`): for each control step (one stamp), the receive times at the recorder
of the simulator's odometry, the sensor message (sonar scan or camera frame), the
policy's setpoints (stamped in their label) and policy/step, and the reward.
Each hop includes one DDS delivery to the recorder. Reads with the Python `mcap` and
`mcap-ros2-support` readers of the test venv.

Usage: $AUV_VENV/bin/python tests/python/bag_latency.py BAG_DIR
"""
import glob
import sys

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

SENSORS = {"sonar/scan": "sonar_publisher", "camera/image_raw": "camera_publisher"}


def hops(sensor):
    return [
        (SENSORS[sensor], "ground_truth/odometry", sensor),
        ("policy_node", sensor, "thrusters/setpoints"),
        ("policy_node (policy/step)", sensor, "policy/step"),
        ("reward_node", sensor, "reward"),
        ("end to end", "ground_truth/odometry", "thrusters/setpoints"),
    ]


def stamp_of(topic, msg):
    if topic.endswith("thrusters/setpoints"):
        label = msg.layout.dim[0].label if msg.layout.dim else ""
        if "@" not in label:
            return None
        sec, nsec = label.split("@")[1].split(".")
        return int(sec) * 10**9 + int(nsec)
    if hasattr(msg, "header"):
        return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
    return None


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    files = sorted(glob.glob(sys.argv[1] + "/*.mcap"))
    if not files:
        sys.exit(f"{sys.argv[1]}: no .mcap files")
    received = {}
    wanted = {t for sensor in SENSORS for _, a, b in hops(sensor) for t in (a, b)}
    for path in files:
        with open(path, "rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _, channel, message, msg in reader.iter_decoded_messages():
                topic = next((t for t in wanted if channel.topic.endswith(t)), None)
                stamp = topic and stamp_of(topic, msg)
                if stamp is not None:
                    received.setdefault(stamp, {}).setdefault(topic, message.log_time)
    seen = {t for r in received.values() for t in r}
    sensor = next((s for s in SENSORS if s in seen), "sonar/scan")
    for name, a, b in hops(sensor):
        ms = sorted((r[b] - r[a]) / 1e6 for r in received.values() if a in r and b in r)
        if not ms:
            print(f"{name:28s} {a} -> {b}: not in the bag")
            continue
        pick = lambda q: ms[min(len(ms) - 1, int(q * len(ms)))]
        print(
            f"{name:28s} {a} -> {b}: median {pick(0.5):.2f} ms, p99 {pick(0.99):.2f} ms, "
            f"max {ms[-1]:.2f} ms over {len(ms)} steps"
        )


if __name__ == "__main__":
    main()
