#!/usr/bin/env python3
"""rclpy next to girona_sim: a teleop and monitor, as a ROS 2 user would write one.

  drive SECONDS A,B,C,D,E [NAMESPACE]
      publish thruster setpoints (std_msgs/Float64MultiArray, unstamped) at 10 Hz for
      SECONDS of wall time while subscribing to girona_sim's standard-type outputs,
      then call ~/reset (std_srvs/Trigger). Prints one JSON line. (episode/events is
      auv_msgs and /tf tf2_msgs, which these wheels do not include.)

  sensors SECONDS [NAMESPACE]
      subscribe to ground truth, sonar/scan, camera/image_raw and camera/camera_info
      for SECONDS; check shapes, ranges and frames, and that every sensor message
      carries the stamp of a ground-truth pose. Prints one JSON line.
"""
import json
import math
import sys
import time

import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, Imu, LaserScan
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST)


def drive(node, seconds, setpoints, ns):
    counts = {}
    last = {}

    def sub(msg_type, topic):
        counts[topic] = 0

        def cb(msg, topic=topic):
            counts[topic] += 1
            last[topic] = msg
        node.create_subscription(msg_type, topic, cb, RELIABLE)

    sub(Clock, "/clock")
    sub(Odometry, f"{ns}/ground_truth/odometry")
    sub(TwistStamped, f"{ns}/dvl/twist")
    sub(Imu, f"{ns}/imu/data")
    pub = node.create_publisher(Float64MultiArray, f"{ns}/thrusters/setpoints", RELIABLE)
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label="thrusters", size=len(setpoints),
                                          stride=len(setpoints))]
    msg.data = setpoints
    end = time.monotonic() + seconds
    next_pub = time.monotonic()
    first_odom = None
    while time.monotonic() < end:
        if time.monotonic() >= next_pub:
            pub.publish(msg)
            next_pub += 0.1
        rclpy.spin_once(node, timeout_sec=0.01)
        if first_odom is None and f"{ns}/ground_truth/odometry" in last:
            first_odom = last[f"{ns}/ground_truth/odometry"]
    odom = last.get(f"{ns}/ground_truth/odometry")
    out = {"counts": counts}
    if odom is not None and first_odom is not None:
        p0, p = first_odom.pose.pose.position, odom.pose.pose.position
        q = odom.pose.pose.orientation
        out["odometry"] = {
            "frame_id": odom.header.frame_id, "child_frame_id": odom.child_frame_id,
            "moved_m": [p.x - p0.x, p.y - p0.y, p.z - p0.z],
            "yaw_rad": math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)),
            "u_m_s": odom.twist.twist.linear.x,
            "stamp_s": odom.header.stamp.sec + odom.header.stamp.nanosec * 1e-9,
        }
    clock = last.get("/clock")
    if clock is not None:
        out["clock_s"] = clock.clock.sec + clock.clock.nanosec * 1e-9
    imu = last.get(f"{ns}/imu/data")
    if imu is not None:
        out["imu_accel_z"] = imu.linear_acceleration.z
    cli = node.create_client(Trigger, f"{ns}/girona_sim/reset")
    if cli.wait_for_service(timeout_sec=10.0):
        fut = cli.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(node, fut, timeout_sec=5.0)
        if fut.done():
            out["reset"] = [fut.result().success, fut.result().message]
    return out


def stamp_ns(header):
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def sensors(node, seconds, ns):
    odom_stamps = set()
    stats = {"scan": {"n": 0, "bad": [], "stamps_ok": 0, "min_range": None},
             "image": {"n": 0, "bad": [], "stamps_ok": 0, "mean": None},
             "info": {"n": 0, "bad": []}}
    pending = []

    def odom_cb(m):
        odom_stamps.add(stamp_ns(m.header))

    def scan_cb(m):
        st = stats["scan"]
        st["n"] += 1
        if len(m.ranges) != 5 or m.header.frame_id != ns.strip("/") + "/sonar" or \
                any(not (m.range_min <= r <= m.range_max) for r in m.ranges):
            st["bad"].append([list(m.ranges), m.header.frame_id, m.range_min, m.range_max])
        low = min(m.ranges) if m.ranges else None
        if low is not None and (st["min_range"] is None or low < st["min_range"]):
            st["min_range"] = low
        pending.append(("scan", stamp_ns(m.header)))

    def image_cb(m):
        st = stats["image"]
        st["n"] += 1
        if m.encoding != "rgb8" or m.step != 3 * m.width or len(m.data) != m.step * m.height \
                or m.header.frame_id != ns.strip("/") + "/camera_optical":
            st["bad"].append([m.width, m.height, m.encoding, m.step, len(m.data), m.header.frame_id])
        st["size"] = [m.width, m.height]
        st["mean"] = sum(m.data[::97]) / max(1, len(m.data[::97]))
        pending.append(("image", stamp_ns(m.header)))

    def info_cb(m):
        st = stats["info"]
        st["n"] += 1
        if m.k[0] <= 0 or m.k[8] != 1.0 or m.width == 0:
            st["bad"].append(list(m.k))
        st["k"] = list(m.k)

    node.create_subscription(Odometry, f"{ns}/ground_truth/odometry", odom_cb, RELIABLE)
    node.create_subscription(LaserScan, f"{ns}/sonar/scan", scan_cb, RELIABLE)
    node.create_subscription(Image, f"{ns}/camera/image_raw", image_cb, RELIABLE)
    node.create_subscription(CameraInfo, f"{ns}/camera/camera_info", info_cb, RELIABLE)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.01)
    for kind, stamp in pending:
        if stamp in odom_stamps:
            stats[kind]["stamps_ok"] += 1
    stats["odometry"] = len(odom_stamps)
    return stats


def main():
    mode = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node("sim_rclpy", namespace="/")
    try:
        if mode == "drive":
            setpoints = [float(v) for v in sys.argv[3].split(",")]
            ns = sys.argv[4] if len(sys.argv) > 4 else "/girona500"
            out = drive(node, float(sys.argv[2]), setpoints, ns)
        elif mode == "sensors":
            ns = sys.argv[3] if len(sys.argv) > 3 else "/girona500"
            out = sensors(node, float(sys.argv[2]), ns)
        else:
            raise SystemExit(f"unknown mode {mode}")
        print(json.dumps(out), flush=True)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
