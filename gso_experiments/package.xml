<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>gso_experiments</name>
  <version>0.1.0</version>
  <description>Scenarios, in-process runner, behaviour measures, sweeps, figures and launch files.</description>
  <maintainer email="gso@example.org">GSO team</maintainer>
  <license>Apache-2.0</license>
  <!-- what this package imports (rosdep keys; python3-mujoco, python3-numba: rosdep.yaml
       of the repository where a distribution lacks them) -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>gso_msgs_py</exec_depend>
  <exec_depend>gso_controller</exec_depend>
  <exec_depend>gso_sim_bridge</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <!-- its launch files, and the ros2 verbs the demo calls (a real ROS 2 install; here the
       project's fallback ros2 stands in) -->
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>launch_yaml</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>ros2bag</exec_depend>
  <exec_depend>ros2param</exec_depend>
  <exec_depend>ros2service</exec_depend>
  <exec_depend>rosbag2_storage_mcap</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
