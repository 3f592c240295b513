<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tvc_bringup</name>
  <version>0.1.0</version>
  <description>Launch files, the graph declaration and configuration of the TVC platform node graph.</description>
  <maintainer email="maintainers@tvc-platform.org">TVC platform maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tvc_sim</exec_depend>
  <exec_depend>tvc_control</exec_depend>
  <exec_depend>tvc_estimation</exec_depend>
  <exec_depend>tvc_daq_bridge</exec_depend>
  <exec_depend>tvc_bags</exec_depend>
  <exec_depend>tvc_viz</exec_depend>
  <exec_depend>tvc_runtime</exec_depend>
  <exec_depend>tvc_model</exec_depend>
  <exec_depend>tvc_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>tvc_interfaces</exec_depend>
  <exec_depend>tvc_model</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>lifecycle_msgs</test_depend>
  <test_depend>python3-mcap-ros2-support-pip</test_depend>
  <test_depend>python3-mcap-pip</test_depend>
  <test_depend>python3-websockets</test_depend>
  <test_depend>tvc_testing</test_depend>
  <test_depend>diagnostic_msgs</test_depend>
  <test_depend>python3-rosbags-pip</test_depend>
  <test_depend>tvc_daq_firmware</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
