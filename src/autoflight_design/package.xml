<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>autoflight_design</name>
  <version>0.1.0</version>
  <description>Design tools (not part of any flying node): the inner loop's gain schedule and the autothrust gains from the plant's trim and linearization, and their linear closed-loop checks.</description>
  <maintainer email="autoflight@example.org">Autoflight developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>autoflight_bringup</exec_depend>
  <exec_depend>autoflight_common</exec_depend>
  <exec_depend>autopilot_node</exec_depend>
  <exec_depend>inner_loop_node</exec_depend>
  <exec_depend>plant_sim_node</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-sympy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>traj_ctrl_node</test_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
