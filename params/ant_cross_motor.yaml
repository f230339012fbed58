# Guidance on legs: cross-motor teaching on Gymnasium's ant.xml (from the installed
# gymnasium package).
# Ant: diagonal legs taught in phase (a trot): leg 4 with leg 2, leg 1 with leg 3, each
# hip and ankle with its partner's, sign -1 (the diagonal legs' joints are mirrored).
# The teaching pairs are the actuators' order in the model file.
/**/scenario:
  ros__parameters:
    title: "ant: cross-motor teaching"
    figure: [pair_correlation, mean_abs_y, displacement_m]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 600.0
    measure_from: 60.0
/**/sim_bridge:
  ros__parameters:
    robot: mjcf
    model: "gymnasium:envs/mujoco/assets/ant.xml"
    sensor_noise: 0.05
    control_period: 0.01
/**/homeokinetic:
  ros__parameters:
    eps_c: 0.1
    eps_a: 0.1
    gamma: 0.01
    wait_for_teaching: true
/**/teacher:
  ros__parameters:
    kind: cross_motor_teacher
    permutation: [4, 5, 6, 7, 0, 1, 2, 3]
    signs: [-1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0]
