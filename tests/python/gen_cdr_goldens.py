#!/usr/bin/env python3
"""Writes msgs/tests/golden/cdr_goldens.json: for each type we mirror (the standard
ones, and ours and COLA2's as build_overlay.sh builds them into the venv), a
deterministically filled message (as JSON), its CDR bytes from
rclpy.serialization.serialize_message, and its full ros2msg schema text assembled the
way rosbag2 does from the Jazzy .msg files installed in the venv.

Run with the test venv (launch_scripts/setup_venv.sh):
  $AUV_VENV/bin/python this_file            regenerate the goldens
  $AUV_VENV/bin/python this_file --check    fail if the committed goldens no longer
                                            match the installed wheels (test.sh runs it)
Fast CDR leaves alignment padding uninitialised, so two runs give different bytes
there; --check compares values, schemas, lengths and rclpy's decoding of our bytes.
"""
import importlib
import json
import os
import re
import sys

from rclpy.serialization import deserialize_message, serialize_message
from rosidl_parser import definition as d

TYPES = [
    "builtin_interfaces/msg/Time", "builtin_interfaces/msg/Duration",
    "std_msgs/msg/Header", "std_msgs/msg/Float32", "std_msgs/msg/Float64MultiArray",
    "std_msgs/msg/MultiArrayLayout", "std_msgs/msg/MultiArrayDimension",
    "std_msgs/msg/UInt32", "std_msgs/msg/String",
    "geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion", "geometry_msgs/msg/Point",
    "geometry_msgs/msg/PointStamped",
    "geometry_msgs/msg/Pose", "geometry_msgs/msg/PoseWithCovariance",
    "geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped",
    "geometry_msgs/msg/TwistWithCovariance", "geometry_msgs/msg/Wrench",
    "geometry_msgs/msg/WrenchStamped", "geometry_msgs/msg/Transform",
    "geometry_msgs/msg/TransformStamped", "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/Imu", "sensor_msgs/msg/FluidPressure", "sensor_msgs/msg/LaserScan", "sensor_msgs/msg/Range",
    "sensor_msgs/msg/Image", "sensor_msgs/msg/CameraInfo",
    "sensor_msgs/msg/RegionOfInterest", "rosgraph_msgs/msg/Clock",
    "std_srvs/srv/Trigger_Request", "std_srvs/srv/Trigger_Response",
    # Our own and COLA2's, from the packages build_overlay.sh built into the venv.
    "auv_msgs/msg/RewardTerm", "auv_msgs/msg/Reward", "auv_msgs/msg/CenterLine",
    "auv_msgs/msg/EpisodeEvent", "auv_msgs/msg/PolicyStep",
    "auv_msgs/msg/ModelChunk", "auv_msgs/msg/ExperienceBatch",
    "auv_msgs/msg/WorkerHello", "auv_msgs/msg/WorkerAssignment",
    "cola2_msgs/msg/DecimalLatLon", "cola2_msgs/msg/NED", "cola2_msgs/msg/RPY",
    "cola2_msgs/msg/NavSts", "cola2_msgs/msg/Setpoints", "cola2_msgs/msg/Bool6Axis",
    "cola2_msgs/msg/GoalDescriptor", "cola2_msgs/msg/BodyVelocityReq",
    "cola2_msgs/msg/BodyForceReq",
    # Not in the Jazzy wheels: build_overlay.sh builds it into the venv.
    "tf2_msgs/msg/TFMessage",
]

FLOATS = {"float", "double", "long double"}


def message_class(name):
    pkg, ns, ty = name.split("/")
    if ns == "srv":
        service, half = ty.split("_")
        return getattr(getattr(importlib.import_module(f"{pkg}.srv"), service), half)
    return getattr(importlib.import_module(f"{pkg}.msg"), ty)


class Filler:
    """Gives every field a distinct value, exactly representable as float32."""

    def __init__(self):
        self.k = 0

    def scalar(self, typ):
        self.k += 1
        if isinstance(typ, d.AbstractString):
            return f"s{self.k}"
        if isinstance(typ, d.NamespacedType):
            return self.fill(message_class("/".join(typ.namespaces + [typ.name]))())
        t = typ.typename
        if t in FLOATS:
            return self.k * 0.25 - 3.0
        if t == "boolean":
            return self.k % 2 == 1
        if t in ("int8", "int16", "int32", "int64"):
            return -self.k * 3
        return self.k % 250  # unsigned, octet, char

    def value(self, typ):
        if isinstance(typ, d.Array):
            return [self.scalar(typ.value_type) for _ in range(typ.size)]
        if isinstance(typ, d.AbstractSequence):
            return [self.scalar(typ.value_type) for _ in range(3)]
        return self.scalar(typ)

    def fill(self, msg):
        for field, typ in zip(msg.get_fields_and_field_types(), msg.SLOT_TYPES):
            v = self.value(typ)
            if isinstance(typ, d.AbstractSequence) and getattr(typ.value_type, "typename", "") == "octet":
                v = bytes(v)
            setattr(msg, field, v)
        return msg


def to_json(msg):
    if not hasattr(msg, "get_fields_and_field_types"):
        return msg
    out = {}
    for field in msg.get_fields_and_field_types():
        v = getattr(msg, field)
        if isinstance(v, (bytes, str)):
            out[field] = v if isinstance(v, str) else list(v)
        elif hasattr(v, "__len__") and not isinstance(v, str):
            out[field] = [to_json(x) if hasattr(x, "get_fields_and_field_types")
                          else x.item() if hasattr(x, "item") else x for x in v]
        else:
            out[field] = to_json(v)
    return out


# rosbag2_cpp LocalMessageDefinitionSource, over the venv's share/ directory.
FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
              "uint16", "int32", "uint32", "int64", "uint64", "string"}


def msg_text(share, name):
    parts = name.split("/")
    pkg, ns, ty = (parts[0], "msg", parts[1]) if len(parts) == 2 else parts
    if ns == "srv":
        service, half = ty.split("_")
        text = open(os.path.join(share, pkg, "srv", service + ".srv")).read()
        request, response = text.split("---\n", 1)
        return request if half == "Request" else response
    return open(os.path.join(share, pkg, ns, ty + ".msg")).read()


def full_text(share, root):
    seen = set()

    def rec(name):
        text = msg_text(share, name)
        pkg = name.split("/")[0]
        deps = set()
        for m in FIELD_TYPE.finditer(text):
            t = m.group(1)
            if t in PRIMITIVES:
                continue
            deps.add(t if "/" in t else f"{pkg}/{t}")
        out = text
        for dep in sorted(deps):
            if dep not in seen:
                seen.add(dep)
                out += "\n" + "=" * 80 + "\nMSG: " + dep + "\n" + rec(dep)
        return out

    return rec(root)


def generate():
    share = os.path.join(sys.prefix, "share")
    goldens = {}
    for name in TYPES:
        msg = Filler().fill(message_class(name)())
        goldens[name] = {"value": to_json(msg), "cdr": serialize_message(msg).hex(),
                         "schema": full_text(share, name)}
    return goldens


def check(path, fresh):
    committed = json.load(open(path))
    problems = []
    if sorted(committed) != sorted(fresh):
        problems.append(f"types differ: {sorted(set(committed) ^ set(fresh))}")
    for name, new in fresh.items():
        old = committed.get(name, {})
        for key in ("schema", "value"):
            if old.get(key) != new.get(key):
                problems.append(f"{name}: {key} differs")
        if "cdr" in new:
            old_cdr = bytes.fromhex(old.get("cdr", ""))
            if len(old_cdr) != len(bytes.fromhex(new["cdr"])):
                problems.append(f"{name}: CDR length differs")
            elif to_json(deserialize_message(old_cdr, message_class(name))) != new["value"]:
                problems.append(f"{name}: committed CDR no longer decodes to the value")
    return problems


def main():
    repo = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    path = os.path.join(repo, "msgs", "tests", "golden", "cdr_goldens.json")
    fresh = generate()
    if sys.argv[1:] == ["--check"]:
        problems = check(path, fresh)
        for p in problems:
            print(f"golden mismatch: {p}", file=sys.stderr)
        if problems:
            sys.exit(f"{path} is stale; regenerate with: python {sys.argv[0]}")
        print(f"{len(fresh)} goldens match the installed wheels")
        return
    with open(path, "w") as f:
        json.dump(fresh, f, indent=1, sort_keys=True)
        f.write("\n")
    print(f"wrote {len(fresh)} goldens to {path}")


if __name__ == "__main__":
    main()
