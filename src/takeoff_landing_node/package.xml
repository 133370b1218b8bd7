<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>takeoff_landing_node</name>
  <version>0.1.0</version>
  <description>Automatic takeoff and landing: runway geometry, takeoff/landing trajectory on the traj_gen interface, phase machine with automatic go-around, ground-roll law.</description>
  <maintainer email="autoflight@example.org">Autoflight developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>autoflight_common</exec_depend>
  <exec_depend>traj_gen_node</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
