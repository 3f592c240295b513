<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tvc_daq_firmware</name>
  <version>0.1.0</version>
  <description>Device side of the PC-DAQ serial protocol: a portable C99 library for the DAQ microcontroller (framing, CRC, sensor-frame encoder, valve-frame decoder, valve rules and watchdog), a reference main loop, and Python bindings for the emulator and the cross-tests.</description>
  <maintainer email="maintainers@tvc-platform.org">TVC platform maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>tvc_model</exec_depend>
  <exec_depend>tvc_sim</exec_depend>
  <exec_depend>tvc_daq_bridge</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-cobs-pip</test_depend>
  <test_depend>python3-serial</test_depend>
  <test_depend>tvc_testing</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
