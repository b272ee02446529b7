# From COLA2 (IQUA Robotics, CIRS Girona) cola2_msgs 24.1.0, as vendored in
# github.com/DoongLi/stonefish_deployment @3124381f (ROS 1), with ROS 2's std_msgs/Header.
# Latitude and longitude, in decimal form.

float64 latitude
float64 longitude

