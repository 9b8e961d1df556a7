<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ccpp_bringup</name>
  <version>0.1.0</version>
  <description>
    Bring ccpp up on a robot or in the simulator: robot.launch.py (perception + planner,
    optionally the ZED wrapper and nav2's lifecycle manager), sim.launch.py (sim + perception +
    planner), parameter files keyed for any namespace, an RViz config, a Foxglove layout and the
    Fast DDS profile that HD720 clouds need.
  </description>
  <maintainer email="ccpp@example.com">ccpp maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ccpp_perception</exec_depend>
  <exec_depend>ccpp_planner</exec_depend>
  <exec_depend>ccpp_sim</exec_depend>
  <!-- with lifecycle_manager:=true; the ZED wrapper (zed:=true) is built from source, see
       docs/dependencies.md -->
  <exec_depend>nav2_lifecycle_manager</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
