<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tvc_daq_bridge</name>
  <version>0.1.0</version>
  <description>Serial bridge to the PIC18F4550 DAQ of the TVC platform: the protocol codec, the lifecycle bridge node (its DAQ emulator is ``tvc_sim emulator``).</description>
  <maintainer email="maintainers@tvc-platform.org">TVC platform maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>tvc_runtime</exec_depend>
  <exec_depend>tvc_model</exec_depend>
  <exec_depend>tvc_interfaces</exec_depend>
  <exec_depend>tvc_runtime</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-serial</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-cobs-pip</exec_depend>
  <exec_depend>python3-crc-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>tvc_testing</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
