<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>ccpp_learning</name>
  <version>0.1.0</version>
  <description>
    Learning and benchmarking for ccpp, off the robot: DQN training, replay, the collector,
    DAgger, privileged teachers, the Gymnasium env, evaluation and ccpp-bench.
  </description>
  <maintainer email="ccpp@example.com">ccpp maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>ccpp_planner</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-torch-pip</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-gymnasium-pip</exec_depend>
  <exec_depend>python3-tensorboard-pip</exec_depend>
  <exec_depend>python3-elkai-pip</exec_depend>
  <exec_depend>python3-flask</exec_depend>
  <exec_depend>python3-ray-pip</exec_depend>

  <test_depend>python3-playwright-pip</test_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
