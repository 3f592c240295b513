<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tvc_sim</name>
  <version>0.1.0</version>
  <description>Plant simulator of the TVC platform: rigid-body dynamics, PDHV hydraulics, sensors; lock-step and real-time nodes; the DAQ emulator on a pseudo-terminal.</description>
  <maintainer email="maintainers@tvc-platform.org">TVC platform maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tvc_runtime</exec_depend>
  <exec_depend>tvc_model</exec_depend>
  <exec_depend>tvc_interfaces</exec_depend>
  <exec_depend>tvc_runtime</exec_depend>
  <exec_depend>tvc_daq_bridge</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>tvc_testing</test_depend>
  <test_depend>tvc_bags</test_depend>
  <test_depend>sensor_msgs</test_depend>
  <test_depend>python3-serial</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
