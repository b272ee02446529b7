# Lets ROS users build auv_msgs with colcon (C++/Python bindings); the Rust crate in
# this directory is independent of it.
cmake_minimum_required(VERSION 3.10)
project(auv_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/RewardTerm.msg"
  "msg/Reward.msg"
  "msg/CenterLine.msg"
  "msg/EpisodeEvent.msg"
  "msg/PolicyStep.msg"
  "msg/ModelChunk.msg"
  "msg/ExperienceBatch.msg"
  "msg/WorkerHello.msg"
  "msg/WorkerAssignment.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
