# rosdep keys this repository's package.xml files use that a ROS distribution's rosdep
# database may lack (checked here with apt-cache on Debian 12: python3-numba, -tqdm,
# -imageio, -pytest-timeout are Debian packages). MuJoCo comes from pip through rosdistro's
# own key python3-mujoco-pip, libode through its key opende (libode-dev).
#   echo "yaml file://$PWD/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/10-gso.list
#   rosdep update && rosdep install --from-paths . --ignore-src -y
python3-numba:
  ubuntu: [python3-numba]
  debian: [python3-numba]
