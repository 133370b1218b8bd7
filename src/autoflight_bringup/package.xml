<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>autoflight_bringup</name>
  <version>0.1.0</version>
  <description>The autoflight command, per-aircraft parameters and flight plans.</description>
  <maintainer email="autoflight@example.org">Autoflight developers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>autoflight_common</exec_depend>
  <exec_depend>autopilot_node</exec_depend>
  <exec_depend>cmd_transform_node</exec_depend>
  <exec_depend>gcs_link_node</exec_depend>
  <exec_depend>inner_loop_node</exec_depend>
  <exec_depend>plant_sim_node</exec_depend>
  <exec_depend>navigation_node</exec_depend>
  <exec_depend>takeoff_landing_node</exec_depend>
  <exec_depend>sensors_node</exec_depend>
  <exec_depend>system_automation_node</exec_depend>
  <exec_depend>traj_ctrl_node</exec_depend>
  <exec_depend>traj_gen_node</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-dask-pip</exec_depend>
  <exec_depend>python3-distributed-pip</exec_depend>
  <exec_depend>python3-pyarrow-pip</exec_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>mcap-ros2-support</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
