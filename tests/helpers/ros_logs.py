"""Not collected by the suite: run by test_test_run.py as a nested pytest whose processes
write ROS logs (a launch, a node); says where they went."""
import os
import subprocess
from pathlib import Path


def test_writes_ros_logs():
    from rosproc import fresh_domain, ros_env
    out = Path(os.environ["GSO_LOGS_OUT"])
    launch = out / "one.launch.yaml"
    launch.write_text("launch:\n- executable: {cmd: 'echo hi', name: e}\n")
    env = ros_env(fresh_domain())
    subprocess.run(["ros2", "launch", str(launch)], env=env, capture_output=True, timeout=60,
                   check=True)
    subprocess.run(["ros2", "run", "gso_controller", "homeokinetic", "--ros-args", "-p",
                    "gama:=1"], env=env, capture_output=True, timeout=60)  # (refused: exit 2)
    (out / "ros_log_dir").write_text(os.environ["ROS_LOG_DIR"])
    assert list(Path(os.environ["ROS_LOG_DIR"]).glob("*/launch.log"))
