# One scenario: the simulator bridge, the controller and the teacher, all configured by the
# scenario's params file (params/<scenario>.yaml: robot, controller, gamma, which teacher).
#   ros2 launch gso_experiments scenario.launch.yaml scenario:=twowheeled_cross_motor mode:=lockstep
#   ros2 launch gso_experiments scenario.launch.yaml scenario:=spherical_distal gamma:=0.05
#   ros2 param set /homeokinetic gamma 0.05        (gamma while it runs)
# gamma given here replaces the params file's; not given, the params file's holds. The other
# arguments are the run's, not the scenario's: their defaults are the nodes' own (a test
# checks that they agree with the parameter tables). Another scenario value (a teacher
# parameter, the robot) is changed in a copy of the params file (params_file:=mine.yaml).
launch:
- arg: {name: scenario, default: "spherical_distal", description: "params/<scenario>.yaml: spherical_free | spherical_distal | spherical_reward_speed | spherical_reward_spin | twowheeled_motor_teaching | twowheeled_cross_motor; Gymnasium's bodies (robot mjcf): ant_free | half_cheetah_free | hopper_free | walker2d_free | swimmer_free | humanoid_free | ant_cross_motor | half_cheetah_cross_motor"}
- arg: {name: params_file, default: "$(find-pkg-share gso_experiments)/params/$(var scenario).yaml", description: "the scenario's params file (default: the one named by scenario)"}
- arg: {name: gamma, default: "", description: "guidance factor gamma (>= 0); empty: the params file's"}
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
# the controller: one entry with gamma from the params file, one with the gamma given.
# gamma is compared as text, never evaluated (its text may be anything a user types); the
# "gamma=" prefix because launch 3.4 reads an empty quoted argument '' as the text '[]'.
- node:
    pkg: gso_controller
    exec: homeokinetic
    name: homeokinetic
    if: $(equals 'gamma=$(var gamma)' gamma=)
    param:
    - {from: $(var params_file)}
    - {name: mode, value: $(var mode)}
    - {name: state_file, value: $(var state_file)}
    - {name: use_sim_time, value: $(var use_sim_time)}
- node:
    pkg: gso_controller
    exec: homeokinetic
    name: homeokinetic
    unless: $(equals 'gamma=$(var gamma)' gamma=)
    param:
    - {from: $(var params_file)}
    - {name: mode, value: $(var mode)}
    - {name: state_file, value: $(var state_file)}
    - {name: use_sim_time, value: $(var use_sim_time)}
    - {name: gamma, value: $(var gamma)}
# the params file's teacher section says which teacher (kind none: the node says so and ends)
- node:
    pkg: gso_controller
    exec: teacher
    name: teacher
    param:
    - {from: $(var params_file)}
    - {name: mode, value: $(var mode)}
    - {name: use_sim_time, value: $(var use_sim_time)}
