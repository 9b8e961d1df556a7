<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ccpp_common</name>
  <version>0.1.0</version>
  <description>
    What the ccpp nodes share: parameters declared from one dataclass (descriptors, ranges,
    run-time updates, generated YAML and docs) and the node main() of ROS 2 Jazzy.
  </description>
  <maintainer email="ccpp@example.com">ccpp maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
