# Paper Fig. 6: TwoWheeled in a cluttered arena with cross-motor teaching y_G1 = y2,
# y_G2 = y1 (both motors teach each other); 20 min runs; eps_C = eps_A = 0.01.
/**/scenario:
  ros__parameters:
    title: "TwoWheeled in a cluttered arena, cross-motor teaching"
    figure: [coverage, mean_abs_v, mean_abs_omega_z, trajectories]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 1200.0
    measure_from: 0.0
/**/sim_bridge:
  ros__parameters:
    robot: twowheeled
    arena: cluttered
    arena_seed: 0
    sensor_noise: 0.05
    control_period: 0.01
/**/homeokinetic:
  ros__parameters:
    n_sensors: 2  # the robot's; the controller's size never comes from a message
    n_motors: 2
    eps_c: 0.01
    eps_a: 0.01
    gamma: 0.01
    wait_for_teaching: true
/**/teacher:
  ros__parameters:
    kind: cross_motor_teacher
    permutation: [1, 0]
    signs: [1.0, 1.0]
