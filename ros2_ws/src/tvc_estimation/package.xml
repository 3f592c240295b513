<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tvc_estimation</name>
  <version>0.1.0</version>
  <description>Attitude estimation of the TVC platform: the thesis complementary filter on rotation matrices, a bias-tracking filter, encoder attitude.</description>
  <maintainer email="maintainers@tvc-platform.org">TVC platform maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tvc_model</exec_depend>
  <exec_depend>tvc_runtime</exec_depend>
  <exec_depend>tvc_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>ament_index_python</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>tvc_testing</test_depend>
  <test_depend>builtin_interfaces</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-vqf-pip</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>tvc_sim</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
