<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>pac2002_ros</name>
  <version>0.1.0</version>
  <description>
    PAC2002 Magic Formula tire model in Python (steady state and transient) with a ROS 2
    tire-force node that publishes per-wheel forces and moments.
  </description>
  <maintainer email="pac2002-ros@example.com">pac2002_ros maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <!-- Optional, not declared: python3-scipy (`pac2002 fit`), python3-matplotlib (plots).
       The code imports them lazily and names the missing package when they are needed. -->

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
