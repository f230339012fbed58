# Guidance on legs: cross-motor teaching on Gymnasium's half_cheetah.xml (from the installed
# gymnasium package).
# HalfCheetah: back and front legs taught in anti-phase (thigh with thigh, shin with
# shin, foot with foot, sign -1).
# The teaching pairs are the actuators' order in the model file.
/**/scenario:
  ros__parameters:
    title: "half_cheetah: cross-motor teaching"
    figure: [pair_correlation, mean_abs_y, displacement_m]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 600.0
    measure_from: 60.0
/**/sim_bridge:
  ros__parameters:
    robot: mjcf
    model: "gymnasium:envs/mujoco/assets/half_cheetah.xml"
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
    permutation: [3, 4, 5, 0, 1, 2]
    signs: [-1.0, -1.0, -1.0, -1.0, -1.0, -1.0]
