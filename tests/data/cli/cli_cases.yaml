# `ros2` commands whose output ours must print as the upstream ros2cli (Jazzy: ros2cli
# 0.32.2, rosidl_runtime_py 0.13.1) printed it; record_cli.py runs them (those with graph:
# true while graph_node.py runs) and writes cli_cases.json: stdout and exit code.
- args: [interface, show, sensor_msgs/msg/JointState]
- args: [interface, show, sensor_msgs/msg/JointState, --no-comments]
- args: [interface, show, sensor_msgs/msg/JointState, --all-comments]
- args: [interface, show, diagnostic_msgs/msg/DiagnosticArray]
- args: [interface, show, diagnostic_msgs/msg/DiagnosticArray, --no-comments]
- args: [interface, show, diagnostic_msgs/msg/DiagnosticArray, --all-comments]
- args: [interface, show, sensor_msgs/msg/BatteryState, --no-comments]
- args: [interface, show, sensor_msgs/msg/BatteryState]
- args: [interface, show, geometry_msgs/msg/PoseWithCovarianceStamped]
- args: [interface, show, geometry_msgs/msg/PoseWithCovarianceStamped, --no-comments]
- args: [interface, show, std_srvs/srv/SetBool]
- args: [interface, show, std_srvs/srv/SetBool, --no-comments]
- args: [interface, show, rcl_interfaces/srv/SetParameters]
- args: [interface, show, rcl_interfaces/srv/SetParameters, --all-comments]
- args: [interface, show, rcl_interfaces/msg/ParameterDescriptor, --no-comments]
- args: [interface, show, std_msgs/msg/Float64MultiArray]
- args: [interface, show, visualization_msgs/msg/MarkerArray, --no-comments]
- args: [interface, show, no_such_pkg/msg/Nothing]
- args: [interface, show, sensor_msgs/msg]
- args: [topic, echo, --once, /cli_js]
  graph: true
- args: [topic, echo, --once, /cli_js, --field, position]
  graph: true
- args: [topic, echo, --once, /cli_js, --field, name]
  graph: true
- args: [topic, echo, --once, /cli_js, --field, header]
  graph: true
- args: [topic, echo, --once, /cli_js, --field, header.stamp.sec]
  graph: true
- args: [topic, echo, --once, /cli_js, --flow-style]
  graph: true
- args: [topic, echo, --once, /cli_js, --csv]
  graph: true
- args: [topic, echo, --once, /cli_js, --csv, --no-arr]
  graph: true
- args: [topic, echo, --once, /cli_js, --csv, -l, "2"]
  graph: true
- args: [topic, echo, --once, /cli_js, --no-arr, --no-str]
  graph: true
- args: [topic, echo, --once, /cli_js, --filter, "m.position[0] > 0", --field, effort]
  graph: true
- args: [topic, echo, --once, /cli_str]
  graph: true
- args: [topic, echo, --once, /cli_str, --raw]
  graph: true
- args: [node, info, /cli_probe]
  graph: true
- args: [node, info, /cli_probe, --include-hidden]
  graph: true
- args: [node, info, cli_probe]
  graph: true
- args: [topic, type, /cli_js]
  graph: true
- args: [topic, type, cli_js]
  graph: true
- args: [topic, type, /nothing_here]
  graph: true
- args: [topic, info, /cli_js]
  graph: true
- args: [topic, list, -t]
  graph: true
- args: [topic, list, --include-hidden-topics]
  graph: true
- args: [service, call, /cli_probe/set, std_srvs/srv/SetBool, "{data: true}"]
  graph: true
- args: [service, call, /cli_probe/set, std_srvs/srv/SetBool, --stdin]
  stdin: "{data: false}"
  graph: true
- args: [service, call, /cli_probe/set, std_srvs/srv/SetBool, "{data: 'yes'}"]
  graph: true
- args: [service, type, /cli_probe/set]
  graph: true
- args: [param, list, /cli_probe]
  graph: true
- args: [param, get, /cli_probe, sizes]
  graph: true
- args: [param, get, /cli_probe, nested.inner.value]
  graph: true
- args: [param, describe, /cli_probe, gain]
  graph: true
- args: [param, dump, /cli_probe]
  graph: true
- args: [run, no_such_pkg, x]
  stderr: true
- args: [run, gso_controller]
  stderr: true
- args: [run, gso_controller, no_such_exe]
  stderr: true
- args: [run, --prefix]
  stderr: true
- args: [run, -h]
- args: [run, --prefix, echo, gso_controller, homeokinetic, -x, --ros-args, -p, "gamma:=0.1"]
- args: [run, --prefix, "echo A  B", gso_controller, homeokinetic]
- args: [topic, find, sensor_msgs/msg/JointState]
  graph: true
- args: [topic, find, std_msgs/msg/String, -c]
  graph: true
- args: [topic, find, std_msgs/msg/String, --include-hidden-topics]
  graph: true
- args: [topic, list, -c]
  graph: true
- args: [service, find, std_srvs/srv/SetBool]
  graph: true
- args: [service, find, std_srvs/srv/SetBool, -c]
  graph: true
- args: [service, list, -c]
  graph: true
- args: [param, list, /cli_probe, --param-type]
  graph: true
- args: [param, delete, /cli_probe, no_such_param]
  graph: true
  stderr: true
- args: [interface, proto, std_msgs/msg/Header]
- args: [interface, proto, sensor_msgs/msg/JointState, --no-quotes]
- args: [interface, proto, std_srvs/srv/SetBool]
- args: [topic, pub, --once, /cli_x, std_msgs/msg/Nope, "{}"]
  stderr: true
- args: [service, call, /cli_x, std_srvs/srv/Nope]
  stderr: true
- args: [param, get, /cli_probe, gain, --timeout, "3"]
  graph: true
- args: [param, list, /cli_probe, --include-hidden-nodes]
  graph: true
- args: [param, get, /cli_probe, gain, --include-hidden-nodes]
  graph: true
- args: [topic, pub, --once, -w, "0", --stdin, /cli_in, std_msgs/msg/String]
  stdin: "data: from stdin"
  graph: true
- args: [service, info, /cli_probe/set]
  graph: true
- args: [service, info, /no_such_service]
  graph: true
- args: [interface, packages]
- args: [pkg, xml, gso_controller]
- args: [pkg, xml, gso_controller, -t, version]
- args: [pkg, xml, gso_controller, -t, depend]
- args: [pkg, xml, no_such_package_q]
- args: [param, set, /cli_probe, gain, 1e-3]
  graph: true
- args: [param, get, /cli_probe, gain]
  graph: true
- args: [param, set, /cli_probe, gain, "2E6"]
  graph: true
- args: [param, get, /cli_probe, gain]
  graph: true
- args: [topic, pub, --once, --max-wait-time-secs, "1", /cli_nobody, std_msgs/msg/String, "{data: hi}"]
  stderr: true
- args: [topic, pub, -w, "0", --max-wait-time-secs, "1", /cli_nobody, std_msgs/msg/String, "{data: hi}"]
  stderr: true
