# Martius, Herrmann & Der 2007: SPHERICAL, reward = speed, r = tanh(|v|/4 - 1): 'about twice the speed'.
# The 2007 protocol (LpzRobots simulations/reinforcement): the controller InvertMotorNStep
# (eps_C = eps_A = 0.1, root error, the sensors' derivatives in the model), control every
# second physics step (50 Hz), sensor noise 0.05 with tau 0.25, pendularrange 0.15,
# motorpowerfactor 150, a foam shell; gamma 0.99 as in 2007 (the controller's C and h
# updates scaled by clip(1 - 0.99 tanh r, 0.01, 2)); the reward from the first step, as
# LpzRobots' main.cpp sets it; reported for minutes 0-5 and 5-30 and in 5-min windows.
/**/scenario:
  ros__parameters:
    title: "SPHERICAL, speed reward (2007)"
    figure: [mean_abs_v, mean_abs_omega_z, spin_share]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 1800.0
    measure_from: 0.0
    windows: [0.0, 300.0, 600.0, 900.0, 1200.0, 1500.0, 1800.0]
/**/sim_bridge:
  ros__parameters:
    robot: spherical
    arena: none
    sensor_noise: 0.05
    noise_tau: 0.25
    control_period: 0.02
    pendular_range: 0.15
    motor_power: 150.0
    substance: foam
/**/homeokinetic:
  ros__parameters:
    n_sensors: 3  # the robot's; the controller's size never comes from a message
    n_motors: 3
    rate_hz: 50.0
    controller: invertmotornstep
    root_error: 3
    use_sd: true
    eps_c: 0.1
    eps_a: 0.1
    gamma: 0.99
    guidance_start: 0.0
    wait_for_teaching: true
/**/teacher:
  ros__parameters:
    kind: reward_teacher
    reward: speed
    speed_reference: 4.0
    spin_reference: 3.0
    scale: 1.0
