# COLA2's message package, the subset the AUV stack uses, for colcon (C/C++/Python
# bindings through the rosidl generators); the Rust types are in auv_msgs::cola2_msgs.
cmake_minimum_required(VERSION 3.10)
project(cola2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/DecimalLatLon.msg"
  "msg/NED.msg"
  "msg/RPY.msg"
  "msg/NavSts.msg"
  "msg/Setpoints.msg"
  "msg/Bool6Axis.msg"
  "msg/GoalDescriptor.msg"
  "msg/BodyVelocityReq.msg"
  "msg/BodyForceReq.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
