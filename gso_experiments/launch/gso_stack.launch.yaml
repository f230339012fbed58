# The bridge and the controller of one scenario; included by each scenario's launch file.
launch:
- arg: {name: params_file, description: "scenario parameter file (params/*.yaml)"}
- arg: {name: gamma, default: "0.01", description: "guidance factor gamma (>= 0)"}
- arg: {name: mode, default: "realtime", description: "realtime | lockstep"}
- arg: {name: physics, default: "mujoco", description: "physics engine: mujoco | ode (libode, the robots as LpzRobots builds them)"}
- arg: {name: seed, default: "0", description: "seed of the sensor noise"}
- arg: {name: duration, default: "0.0", description: "pause the simulation at this sim time, s (0: run on)"}
- arg: {name: real_time_factor, default: "1.0", description: "realtime mode: sim s per wall s"}
- arg: {name: state_file, default: "", description: "controller state file ('' : none)"}
- arg: {name: start_paused, default: "false", description: "start the simulation paused (resume: ros2 service call /sim_bridge/pause std_srvs/srv/SetBool '{data: false}')"}
- arg: {name: use_sim_time, default: "true", description: "nodes on the bridge's /clock (the simulation); false: wall time"}
- node:
    pkg: gso_sim_bridge
    exec: sim_bridge
    name: sim_bridge
    param:
    - {from: $(var params_file)}
    - {name: mode, value: $(var mode)}
    - {name: physics, value: $(var physics)}
    - {name: seed, value: $(var seed)}
    - {name: duration, value: $(var duration)}
    - {name: real_time_factor, value: $(var real_time_factor)}
    - {name: start_paused, value: $(var start_paused)}
- node:
    pkg: gso_controller
    exec: homeokinetic
    name: homeokinetic
    param:
    - {from: $(var params_file)}
    - {name: mode, value: $(var mode)}
    - {name: gamma, value: $(var gamma)}
    - {name: state_file, value: $(var state_file)}
    - {name: use_sim_time, value: $(var use_sim_time)}
