<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ywagon_servo</name>
  <version>0.1.0</version>
  <description>The CMOT controller card: jerk-limited trajectory planner, velocity estimators, state feedback with integral action by pole placement and feedforward, run by a timer at the 420 us sample period.</description>
  <maintainer email="ywagon@example.com">ywagon emulator developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>ywagon_msgs</exec_depend>
  <exec_depend>ywagon_common</exec_depend>
  <exec_depend>python3-numpy</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
