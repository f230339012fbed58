# Analysis variant of Fig. 6 (not the paper's protocol): the same obstacle density in an
# arena twice as wide (20 m x 20 m, 48 obstacles instead of 10 m x 10 m, 12), to see how
# much of the coverage trend is the arena's size (docs/results.md, Fig. 6).
/**/scenario:
  ros__parameters:
    title: "TwoWheeled in a 20 m cluttered arena, cross-motor teaching"
    figure: [coverage, mean_abs_v, mean_abs_omega_z, trajectories]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 1200.0
    measure_from: 0.0
/**/sim_bridge:
  ros__parameters:
    robot: twowheeled
    arena: cluttered
    arena_size: 10.0
    obstacles: 48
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
