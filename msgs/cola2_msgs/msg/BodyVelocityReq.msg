# From COLA2 (IQUA Robotics, CIRS Girona) cola2_msgs 24.1.0, as vendored in
# github.com/DoongLi/stonefish_deployment @3124381f (ROS 1), with ROS 2's std_msgs/Header.
# Body frame vehicle velocity request.
# Coordinate units are metres/sec and radians/sec.
# NB: Coordinate frame used is ROS standard [forward, left, up],
# to simplify integration with arm control systems.

# header.frame_id should be set to the base_link frame of the vehicle.
std_msgs/Header header

GoalDescriptor goal

geometry_msgs/Twist twist

# Axes of control to disable, in body frame.
Bool6Axis disable_axis
