#!/usr/bin/env bash
# Builds the upstream oracle the recordings in tests/data/{launch,cli} come from: the jazzy
# branches of ros2/launch, launch_ros, ros2cli and rosidl_runtime_py, installed beside the
# rclpy wheels of .venv, with a `ros2` wrapper that runs the upstream ros2cli.
#   tests/data/build_upstream.sh DIR MIRRORS
# MIRRORS: a folder with <owner>+<name>/repo bare git directories (ros2+launch, ...).
# Then, after `source ros_ws/activate`: PATH=DIR:$PATH python tests/data/launch/record_launch.py
set -euo pipefail
dir=$(realpath -m "$1"); mirrors=$2
repo=$(cd "$(dirname "$0")/../.." && pwd)
py=$repo/.venv/bin/python
mkdir -p "$dir/src" "$dir/site"
for name in launch launch_ros ros2cli rosidl_runtime_py; do
    rm -rf "$dir/src/$name" && mkdir -p "$dir/src/$name"
    git --git-dir="$mirrors/ros2+$name/repo" archive jazzy | tar -x -C "$dir/src/$name"
done
"$py" -m pip install -q --target "$dir/site" osrf_pycommon psutil lark
for pkg in launch/launch launch/launch_xml launch/launch_yaml launch_ros/launch_ros \
        launch_ros/ros2launch ros2cli/ros2cli ros2cli/ros2param ros2cli/ros2node \
        ros2cli/ros2topic ros2cli/ros2service ros2cli/ros2run ros2cli/ros2pkg \
        ros2cli/ros2interface rosidl_runtime_py; do
    "$py" -m pip install -q --no-deps --target "$dir/site" "$dir/src/$pkg"
done
# only imported by launch_ros: empty service classes
mkdir -p "$dir/site/composition_interfaces/srv"
touch "$dir/site/composition_interfaces/__init__.py"
{
    for srv in LoadNode UnloadNode ListNodes; do
        printf 'class %s:\n    class Request:\n        pass\n\n    class Response:\n        pass\n\n\n' "$srv"
    done
} > "$dir/site/composition_interfaces/srv/__init__.py"
# pip --target installs no data files: the ament index entries and launch's grammar
index=$dir/site/share/ament_index/resource_index/packages
mkdir -p "$index" "$dir/site/share/launch/frontend"
for pkg in launch launch_xml launch_yaml launch_ros ros2launch ros2cli ros2interface; do
    touch "$index/$pkg"
done
cp "$dir/src/launch/launch/share/launch/frontend/grammar.lark" "$dir/site/share/launch/frontend/"
cat > "$dir/ros2" <<WRAP
#!/usr/bin/env bash
export PYTHONPATH="$dir/site\${PYTHONPATH:+:\$PYTHONPATH}"
export AMENT_PREFIX_PATH="\${AMENT_PREFIX_PATH:+\$AMENT_PREFIX_PATH:}$dir/site"
exec python -c 'from ros2cli.cli import main; import sys; sys.exit(main())' "\$@"
WRAP
chmod +x "$dir/ros2"
echo "upstream ros2: $dir/ros2"
