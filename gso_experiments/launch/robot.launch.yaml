# The controller and a teacher against a robot's own topics, without our bridge (README
# "Running on your robot"): ros2_control's /joint_states in, commands out. The teacher is the
# params file's teacher section (cross_motor_teacher or motor_teacher: they need no simulator).
#   ros2 launch gso_experiments robot.launch.yaml gamma:=0.01
launch:
- arg: {name: params_file, default: "$(find-pkg-share gso_experiments)/params/robots/twowheeled_ros2_control.yaml", description: "the robot's parameter file (joints, scales, sizes)"}
- arg: {name: gamma, default: "0.0", description: "guidance factor gamma (>= 0); 0: pure homeokinesis"}
- arg: {name: use_sim_time, default: "false", description: "true only if the robot is simulated and publishes /clock"}
- arg: {name: sensor_topic, default: "/joint_states", description: "sensor_msgs/JointState from the robot"}
- arg: {name: command_topic, default: "/forward_command_controller/commands", description: "std_msgs/Float64MultiArray to the robot"}
- arg: {name: state_file, default: "", description: "controller state file ('' : none)"}
- node:
    pkg: gso_controller
    exec: homeokinetic
    name: homeokinetic
    param:
    - {from: $(var params_file)}
    - {name: mode, value: realtime}
    - {name: gamma, value: $(var gamma)}
    - {name: state_file, value: $(var state_file)}
    - {name: use_sim_time, value: $(var use_sim_time)}
    remap:
    - {from: sensors, to: $(var sensor_topic)}
    - {from: commands, to: $(var command_topic)}
- node:
    pkg: gso_controller
    exec: teacher
    name: teacher
    param:
    - {from: $(var params_file)}
    - {name: mode, value: realtime}
    - {name: use_sim_time, value: $(var use_sim_time)}
    remap:
    - {from: sensors, to: $(var sensor_topic)}
