<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gcs_link_node</name>
  <version>0.1.0</version>
  <description>MAVLink 2 ground-station link: telemetry, mission protocol, commands, signing.</description>
  <maintainer email="autoflight@example.org">Autoflight developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>autoflight_common</exec_depend>
  <exec_depend>traj_gen_node</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-pymavlink-pip</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
