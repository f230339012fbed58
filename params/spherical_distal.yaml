# Paper Fig. 5: SPHERICAL with distal (sensor) teaching x_G = (0, x2, x3): prefer rolling
# about internal axis 1. Protocol: 60 min runs, guidance from 10 min on (the first 10 min
# are excluded from the measures); eps_C = eps_A = 0.1.
/**/scenario:
  ros__parameters:
    title: "SPHERICAL, distal teaching x_G = (0, x2, x3) (lower bars clipped at 0)"
    figure: [axis_shares, behaviour_changes]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 3600.0
    measure_from: 600.0      # s; measures are taken from here on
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
    gamma: 0.01
    guidance_start: 600.0
    wait_for_teaching: true
/**/teacher:
  ros__parameters:
    kind: sensor_teacher
    rule: ['0', 'keep', 'keep']
