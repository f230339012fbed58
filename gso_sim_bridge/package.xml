<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gso_sim_bridge</name>
  <version>0.1.0</version>
  <description>The robots on MuJoCo and on ODE (libode, as LpzRobots builds them), the physics core (no ROS) and the simulator bridge node.</description>
  <maintainer email="gso@example.org">GSO team</maintainer>
  <license>Apache-2.0</license>
  <!-- what this package imports (rosdep keys; python3-mujoco, python3-numba: rosdep.yaml
       of the repository where a distribution lacks them) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>gso_msgs_py</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-imageio</exec_depend>
  <!-- libode (ODE 0.16, LpzRobots' engine) for physics ode; rosdistro's key installs
       libode-dev on Debian/Ubuntu (which brings libode8) -->
  <exec_depend>opende</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
