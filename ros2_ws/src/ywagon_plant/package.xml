<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ywagon_plant</name>
  <version>0.1.0</version>
  <description>The emulated Y- or X-axis rig: servo amplifier (reference line, current limit, current loop), Anorad linear motor (force fall-off, ripple), wagon with ball or air bearings (friction, stick-slip, cable chain, cogging, bearing yaw, air supply), flexible payload, moving frame, disturbances, injectable faults and the 0.5 um incremental encoder, integrated at fixed sub-steps of the servo period.</description>
  <maintainer email="ywagon@example.com">ywagon emulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>ywagon_msgs</exec_depend>
  <exec_depend>ywagon_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-numba</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
