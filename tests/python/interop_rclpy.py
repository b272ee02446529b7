#!/usr/bin/env python3
"""rclpy side of the interop tests (tests/tests/interop.rs starts it with the test
venv). Each mode prints one JSON line on stdout.

  receive N  subscribe to every topic the Rust interop_probe publishes, check each
             field against the payload formulas (auv_tests::payloads), count frames
  send N     publish thruster setpoints and DVL twists for the Rust probe to check
  graph      list the Rust node and its topics, get and set its parameters
  ping N     round trips through the Rust probe's pong mode
  clock N    publish /clock (rosgraph_msgs/Clock) from 0 to N s in 0.1 s steps
  trigger N SERVICE
             call std_srvs/Trigger SERVICE N times with one client, time each call
  trigger_server N
             serve ~/trigger (std_srvs/Trigger) for N calls, answering "call k"
"""
import json
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import Odometry
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Image, Imu, LaserScan
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, UInt32

RELIABLE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                      history=HistoryPolicy.KEEP_LAST)
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     history=HistoryPolicy.KEEP_LAST)


def f(k, i):
    return k + 0.25 * i


def check_stamp(msg, k, frame):
    return (msg.header.stamp.sec == k and msg.header.stamp.nanosec == k * 1000
            and msg.header.frame_id == frame)


def twist_ok(t, k):
    lin, ang = t.linear, t.angular
    return [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z] == [f(k, i) for i in range(3, 9)]


def cov_ok(c, n, k):
    return list(c) == [f(k, i) for i in range(n)]


def check_scan(m):
    k = m.header.stamp.sec
    return k, (check_stamp(m, k, "girona500/sonar") and list(m.ranges) == [f(k, i) for i in range(5)]
               and abs(m.angle_min + 1.0) < 1e-6 and abs(m.range_max - 10.0) < 1e-6)


def image_checker(width, height):
    rows = np.arange(height, dtype=np.int64)[:, None, None]
    cols = np.arange(width, dtype=np.int64)[None, :, None]
    chans = np.arange(3, dtype=np.int64)[None, None, :]
    base = rows + cols + chans

    def check(m):
        k = m.header.stamp.sec
        ok = (check_stamp(m, k, "girona500/camera_optical") and m.width == width
              and m.height == height and m.encoding == "rgb8" and m.step == width * 3)
        if ok:
            got = np.frombuffer(bytes(m.data), dtype=np.uint8).reshape(height, width, 3)
            ok = np.array_equal(got, ((base + k) % 251).astype(np.uint8))
        return k, ok
    return check


def check_odom(m):
    k = m.header.stamp.sec
    p = m.pose.pose
    return k, (check_stamp(m, k, "world") and m.child_frame_id == "girona500/base_link"
               and [p.position.x, p.position.y, p.position.z] == [f(k, 0), f(k, 1), f(k, 2)]
               and [p.orientation.z, p.orientation.w] == [0.6, 0.8]
               and cov_ok(m.pose.covariance, 36, k) and twist_ok(m.twist.twist, k)
               and cov_ok(m.twist.covariance, 36, k))


def check_twist(m):
    k = m.header.stamp.sec
    return k, check_stamp(m, k, "girona500/base_link") and twist_ok(m.twist, k)


def check_imu(m):
    k = m.header.stamp.sec
    a, l = m.angular_velocity, m.linear_acceleration
    return k, (check_stamp(m, k, "girona500/imu") and [m.orientation.z, m.orientation.w] == [0.6, 0.8]
               and [a.x, a.y, a.z] == [f(k, i) for i in range(6, 9)]
               and [l.x, l.y, l.z] == [f(k, i) for i in range(3, 6)]
               and cov_ok(m.orientation_covariance, 9, k)
               and cov_ok(m.angular_velocity_covariance, 9, k)
               and cov_ok(m.linear_acceleration_covariance, 9, k))


def check_setpoints(m):
    k = int(m.data[0]) if len(m.data) else -1
    dim = m.layout.dim
    return k, (list(m.data) == [f(k, i) for i in range(5)] and len(dim) == 1
               and dim[0].label == "thrusters" and dim[0].size == 5)


def check_clock(m):
    k = m.clock.sec
    return k, m.clock.nanosec == k * 1000


TOPICS = [
    ("sonar/scan", LaserScan, RELIABLE, check_scan),
    ("camera/image_small", Image, qos_profile_sensor_data, image_checker(320, 240)),
    ("camera/image_large", Image, qos_profile_sensor_data, image_checker(640, 480)),
    ("ground_truth/odometry", Odometry, RELIABLE, check_odom),
    ("dvl/twist", TwistStamped, RELIABLE, check_twist),
    ("imu/data", Imu, RELIABLE, check_imu),
    ("thrusters/setpoints", Float64MultiArray, RELIABLE, check_setpoints),
    ("/clock", Clock, RELIABLE, check_clock),
]


def receive(node, count, timeout):
    stats = {}
    for name, typ, qos, check in TOPICS:
        s = stats[name] = {"received": 0, "ok": 0, "seen": set(), "bad": None}

        def cb(msg, s=s, check=check):
            k, ok = check(msg)
            s["received"] += 1
            s["seen"].add(k)
            if ok:
                s["ok"] += 1
            elif s["bad"] is None:
                s["bad"] = str(msg)[:300]
        node.create_subscription(typ, name, cb, qos)
    deadline = time.time() + timeout
    while time.time() < deadline and any(len(s["seen"]) < count for s in stats.values()):
        rclpy.spin_once(node, timeout_sec=0.05)
    end = time.time() + 1.0  # late frames
    while time.time() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    for s in stats.values():
        s["distinct"] = len(s.pop("seen"))
    return {"count": count, "topics": stats}


def wait_for(node, predicate, timeout):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return False


def send(node, count, rate):
    sp = node.create_publisher(Float64MultiArray, "thrusters/setpoints", RELIABLE)
    tw = node.create_publisher(TwistStamped, "dvl/twist", RELIABLE)
    ready = []
    node.create_subscription(UInt32, "probe/ready", lambda m: ready.append(m), LATCHED)
    ok = wait_for(node, lambda: ready and sp.get_subscription_count() and tw.get_subscription_count(), 20)
    if not ok:
        return {"error": "Rust subscriber did not appear"}
    time.sleep(0.5)
    for k in range(count):
        m = Float64MultiArray(data=[f(k, i) for i in range(5)])
        m.layout.dim = [MultiArrayDimension(label="thrusters", size=5, stride=5)]
        sp.publish(m)
        t = TwistStamped()
        t.header.stamp.sec, t.header.stamp.nanosec = k, k * 1000
        t.header.frame_id = "girona500/base_link"
        (t.twist.linear.x, t.twist.linear.y, t.twist.linear.z,
         t.twist.angular.x, t.twist.angular.y, t.twist.angular.z) = [f(k, i) for i in range(3, 9)]
        tw.publish(t)
        rclpy.spin_once(node, timeout_sec=1.0 / rate)
    wait_for(node, lambda: False, 1.0)
    return {"sent": count}


def call(node, srv_type, name, request):
    cli = node.create_client(srv_type, name)
    if not cli.wait_for_service(timeout_sec=10.0):
        raise RuntimeError(f"service {name} not available")
    fut = cli.call_async(request)
    rclpy.spin_until_future_complete(node, fut, timeout_sec=10.0)
    return fut.result()


def graph(node, target):
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
    from rcl_interfaces.msg import Log
    ns, name = target.rsplit("/", 1)
    ns = ns or "/"
    logger = target.strip("/").replace("/", ".")
    logs = []
    rosout_qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
    node.create_subscription(Log, "/rosout", lambda m: logs.append(m.name), rosout_qos)
    found = wait_for(node, lambda: (name, ns) in node.get_node_names_and_namespaces(), 20)
    wait_for(node, lambda: any(t.startswith(ns) for t, _ in node.get_topic_names_and_types()), 5)
    out = {"node_found": found,
           "nodes": [f"{n_ns.rstrip('/')}/{n}" for n, n_ns in node.get_node_names_and_namespaces()],
           "topics": {t: ty for t, ty in node.get_topic_names_and_types()}}
    listed = call(node, ListParameters, f"{target}/list_parameters", ListParameters.Request())
    out["parameters"] = sorted(listed.result.names)
    got = call(node, GetParameters, f"{target}/get_parameters", GetParameters.Request(names=["count"]))
    out["count"] = got.values[0].integer_value if got.values else None

    def set_param(pname, **value):
        p = Parameter(name=pname, value=ParameterValue(**value))
        r = call(node, SetParameters, f"{target}/set_parameters", SetParameters.Request(parameters=[p]))
        return {"successful": r.results[0].successful, "reason": r.results[0].reason}
    out["set_count"] = set_param("count", type=ParameterType.PARAMETER_INTEGER, integer_value=11)
    out["set_out_of_range"] = set_param("rate_hz", type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0)
    out["set_wrong_type"] = set_param("count", type=ParameterType.PARAMETER_STRING, string_value="x")
    got = call(node, GetParameters, f"{target}/get_parameters", GetParameters.Request(names=["count"]))
    out["count_after_set"] = got.values[0].integer_value
    wait_for(node, lambda: logger in logs, 5)
    out["rosout_from_node"] = logs.count(logger)
    return out


def ping(node, count):
    pub = node.create_publisher(Float64MultiArray, "ping", RELIABLE)
    replies = []
    node.create_subscription(Float64MultiArray, "pong", lambda m: replies.append(m.data[0]), RELIABLE)
    if not wait_for(node, lambda: pub.get_subscription_count() and node.count_publishers("pong"), 20):
        return {"error": "pong node not found"}
    time.sleep(0.5)
    rtts, lost = [], 0
    for seq in range(count + 10):
        replies.clear()
        t0 = time.perf_counter()
        pub.publish(Float64MultiArray(data=[float(seq)]))
        if wait_for(node, lambda: float(seq) in replies, 1.0):
            if seq >= 10:
                rtts.append((time.perf_counter() - t0) * 1e6)
        else:
            lost += 1
    rtts.sort()
    pct = lambda p: rtts[round((len(rtts) - 1) * p)] if rtts else None
    return {"n": len(rtts), "lost": lost, "median_us": pct(0.5), "p99_us": pct(0.99)}


def clock(node, seconds):
    pub = node.create_publisher(Clock, "/clock", RELIABLE)
    wait_for(node, lambda: pub.get_subscription_count() > 0, 20)
    for step in range(int(seconds * 10) + 1):
        m = Clock()
        m.clock.sec, m.clock.nanosec = step // 10, (step % 10) * 100_000_000
        pub.publish(m)
        rclpy.spin_once(node, timeout_sec=0.01)
    wait_for(node, lambda: False, 0.5)
    return {"last_s": seconds, "clock_types": dict(node.get_topic_names_and_types()).get("/clock")}


def trigger(node, count, name):
    from std_srvs.srv import Trigger
    cli = node.create_client(Trigger, name)
    t0 = time.perf_counter()
    if not cli.wait_for_service(timeout_sec=20.0):
        return {"error": f"service {name} not available"}
    matched_s = time.perf_counter() - t0
    types = dict(node.get_service_names_and_types()).get(name)
    rtts, replies, lost = [], [], 0
    for _ in range(count):
        t0 = time.perf_counter()
        fut = cli.call_async(Trigger.Request())
        rclpy.spin_until_future_complete(node, fut, timeout_sec=5.0)
        if not fut.done():
            cli.remove_pending_request(fut)
            lost += 1
            continue
        rtts.append((time.perf_counter() - t0) * 1e6)
        r = fut.result()
        replies.append([r.success, r.message])
    first = rtts[0] if rtts else None
    rtts.sort()
    pct = lambda p: rtts[round((len(rtts) - 1) * p)] if rtts else None
    return {"calls": count, "lost": lost, "replies": replies, "matched_s": matched_s, "types": types,
            "first_us": first, "median_us": pct(0.5), "p99_us": pct(0.99), "max_us": pct(1.0)}


def trigger_server(node, count):
    from std_srvs.srv import Trigger
    served = [0]

    def answer(_request, response):
        served[0] += 1
        response.success, response.message = True, f"call {served[0]}"
        return response
    srv = node.create_service(Trigger, "~/trigger", answer)
    wait_for(node, lambda: served[0] >= count, 60)
    wait_for(node, lambda: False, 0.5)  # the last response is still being sent
    return {"service": srv.service_name, "served": served[0]}


def main():
    mode = sys.argv[1]
    arg = sys.argv[2] if len(sys.argv) > 2 else None
    rclpy.init()
    node = rclpy.create_node("interop_rclpy", namespace="/")
    try:
        if mode == "receive":
            out = receive(node, int(arg), timeout=60.0)
        elif mode == "send":
            out = send(node, int(arg), rate=10.0)
        elif mode == "graph":
            out = graph(node, arg)
        elif mode == "clock":
            out = clock(node, int(arg))
        elif mode == "ping":
            out = ping(node, int(arg))
        elif mode == "trigger":
            out = trigger(node, int(arg), sys.argv[3])
        elif mode == "trigger_server":
            out = trigger_server(node, int(arg))
        else:
            raise SystemExit(f"unknown mode {mode}")
        print(json.dumps(out))
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main()
