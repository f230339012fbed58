# Scenario twowheeled_cross_motor: the bridge, the controller and the cross_motor_teacher, with params/twowheeled_cross_motor.yaml.
#   ros2 launch gso_experiments twowheeled_cross_motor.launch.yaml gamma:=0.05 mode:=lockstep
launch:
- arg: {name: gamma, default: "0.01", description: "guidance factor gamma (>= 0)"}
- arg: {name: mode, default: "realtime", description: "realtime | lockstep"}
- arg: {name: physics, default: "mujoco", description: "physics engine: mujoco | ode"}
- arg: {name: seed, default: "0", description: "seed of the sensor noise"}
- arg: {name: duration, default: "0.0", description: "pause the simulation at this sim time, s (0: run on)"}
- arg: {name: real_time_factor, default: "1.0", description: "realtime mode: sim s per wall s"}
- arg: {name: state_file, default: "", description: "controller state file ('' : none)"}
- arg: {name: start_paused, default: "false", description: "start the simulation paused"}
- arg: {name: use_sim_time, default: "true", description: "nodes on the bridge's /clock (the simulation); false: wall time"}
- arg: {name: params_file, default: "$(find-pkg-share gso_experiments)/params/twowheeled_cross_motor.yaml"}
- include:
    file: $(find-pkg-share gso_experiments)/launch/gso_stack.launch.yaml
    arg:
    - {name: params_file, value: $(var params_file)}
    - {name: gamma, value: $(var gamma)}
    - {name: mode, value: $(var mode)}
    - {name: physics, value: $(var physics)}
    - {name: seed, value: $(var seed)}
    - {name: duration, value: $(var duration)}
    - {name: real_time_factor, value: $(var real_time_factor)}
    - {name: state_file, value: $(var state_file)}
    - {name: start_paused, value: $(var start_paused)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: gso_controller
    exec: cross_motor_teacher
    name: cross_motor_teacher
    param:
    - {from: $(var params_file)}
    - {name: mode, value: $(var mode)}
    - {name: use_sim_time, value: $(var use_sim_time)}
