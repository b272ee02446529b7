"""Writes the first STEPS steps of auv_bag's sample (odometry, setpoints, image: the
standard types) with the `rosbags` writer (rosbag2 version 9, MCAP storage), so the
Rust reader and bag_play are tested on a bag of another rosbag2 writer.

    python bag_write_rosbags.py BAG_DIR STEPS
"""
import sys

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

import bag_sample

TS = get_typestore(Stores.ROS2_JAZZY)
T = TS.types


def stamp(i):
    t = bag_sample.START_NS + i * bag_sample.PERIOD_NS
    return T['builtin_interfaces/msg/Time'](sec=t // 10**9, nanosec=t % 10**9)


def header(i, frame):
    return T['std_msgs/msg/Header'](stamp=stamp(i), frame_id=frame)


def odometry(i):
    x = float(i)
    cov = np.zeros(36)
    cov[0], cov[35] = 0.25, x
    pose = T['geometry_msgs/msg/Pose'](
        position=T['geometry_msgs/msg/Point'](x=0.5 * x, y=-x, z=-2.0),
        orientation=T['geometry_msgs/msg/Quaternion'](x=0.0, y=0.0, z=0.0, w=1.0))
    zero = T['geometry_msgs/msg/Vector3'](x=0.0, y=0.0, z=0.0)
    twist = T['geometry_msgs/msg/Twist'](
        linear=T['geometry_msgs/msg/Vector3'](x=0.125 * x, y=0.0, z=0.0), angular=zero)
    return T['nav_msgs/msg/Odometry'](
        header=header(i, 'world'), child_frame_id='girona500/base_link',
        pose=T['geometry_msgs/msg/PoseWithCovariance'](pose=pose, covariance=cov),
        twist=T['geometry_msgs/msg/TwistWithCovariance'](twist=twist, covariance=np.zeros(36)))


def setpoints(i):
    x = float(i)
    dim = T['std_msgs/msg/MultiArrayDimension'](label='thrusters', size=5, stride=5)
    layout = T['std_msgs/msg/MultiArrayLayout'](dim=[dim], data_offset=0)
    return T['std_msgs/msg/Float64MultiArray'](
        layout=layout, data=np.array([0.25 * x, -0.25 * x, 0.0, 0.0, 0.5]))


def image(i):
    data = np.array([(i * 7 + j) % 256 for j in range(36)], dtype=np.uint8)
    return T['sensor_msgs/msg/Image'](header=header(i, 'girona500/camera'), height=3, width=4,
                                      encoding='rgb8', is_bigendian=0, step=12, data=data)


def main(path, steps):
    topics = [('/girona500/ground_truth/odometry', 'nav_msgs/msg/Odometry', odometry),
              ('/girona500/thrusters/setpoints', 'std_msgs/msg/Float64MultiArray', setpoints),
              ('/girona500/camera/image_raw', 'sensor_msgs/msg/Image', image)]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conns = [(writer.add_connection(t, ty, typestore=TS), ty, f) for t, ty, f in topics]
        for i in range(steps):
            t = bag_sample.START_NS + i * bag_sample.PERIOD_NS + bag_sample.LATENCY_NS
            for conn, ty, make in conns:
                writer.write(conn, t, TS.serialize_cdr(make(i), ty))


if __name__ == '__main__':
    main(sys.argv[1], int(sys.argv[2]))
