# From COLA2 (IQUA Robotics, CIRS Girona) cola2_msgs 24.1.0, as vendored in
# github.com/DoongLi/stonefish_deployment @3124381f (ROS 1), with ROS 2's std_msgs/Header.
bool x
bool y
bool z
bool roll
bool pitch
bool yaw

