# Paper Fig. 3: SPHERICAL, no guidance; rolling modes come and go.
/**/scenario:
  ros__parameters:
    title: "SPHERICAL, no guidance"
    figure: [mean_abs_v, mean_abs_omega_z, spin_share]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 600.0          # s of simulated time
/**/sim_bridge:
  ros__parameters:
    robot: spherical
    arena: none
    sensor_noise: 0.05
    control_period: 0.01
/**/homeokinetic:
  ros__parameters:
    n_sensors: 3  # the robot's; the controller's size never comes from a message
    n_motors: 3
    eps_c: 0.1
    eps_a: 0.1
    gamma: 0.0
/**/teacher:
  ros__parameters:
    kind: none  # none | motor_teacher | sensor_teacher | cross_motor_teacher | reward_teacher
