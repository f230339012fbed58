<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gso_experiments</name>
  <version>0.1.0</version>
  <description>Scenarios, in-process runner, behaviour measures, sweeps, figures and launch files.</description>
  <maintainer email="gso@example.org">GSO team</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>gso_controller</exec_depend>
  <exec_depend>gso_sim_bridge</exec_depend>
  <exec_depend>gso_msgs_py</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
