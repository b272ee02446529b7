# From COLA2 (IQUA Robotics, CIRS Girona) cola2_msgs 24.1.0, as vendored in
# github.com/DoongLi/stonefish_deployment @3124381f (ROS 1), with ROS 2's std_msgs/Header.
# Orientation or orientation velocity in a frame consistent with the right-handed NED coordinate frame.

# Fixed-axis roll, in radians. Positive clockwise rotation about the X axis, looking forward.
float32 roll

# Fixed-axis pitch, in radians. Positive upwards rotation of the vehicle nose about the Y axis.
float32 pitch

# Fixed-axis yaw, in radians. Positive clockwise rotation about the Z axis, looking down.
float32 yaw

