<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tvc_runtime</name>
  <version>0.1.0</version>
  <description>What every TVC node executable shares: start, spin and shut down one rclpy node, with one exit status for invalid parameters; message authentication (HMAC-SHA256 tags, key files).</description>
  <maintainer email="maintainers@tvc-platform.org">TVC platform maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tvc_model</exec_depend>
  <exec_depend>tvc_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>std_msgs</test_depend>
  <test_depend>visualization_msgs</test_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>tvc_testing</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
