<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>cola2_msgs</name>
  <version>24.1.0</version>
  <description>The subset of COLA2's cola2_msgs (IQUA Robotics / CIRS Girona) that the AUV
    stack speaks on a Girona 500's ROS 2 graph: navigation (NavSts), thruster setpoints and
    body velocity and force requests. Field for field as COLA2 defines them; each .msg
    names its source.</description>
  <maintainer email="auv-team@example.org">AUV team</maintainer>
  <!-- The definitions are COLA2's; its package.xml gives this licence. -->
  <license>Iqua Robotics</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
