# Variant of twowheeled_motor_teaching.yaml: sine target only (no square wave), to see
# how much of E_G comes from the square-wave reversals. Used by scripts/reproduce_paper.sh.
/**/scenario:
  ros__parameters:
    title: "TwoWheeled, motor teaching (sine)"
    figure: [teaching_error]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 300.0
    measure_from: 60.0
/**/sim_bridge:
  ros__parameters:
    robot: twowheeled
    arena: walls
    sensor_noise: 0.05
    control_period: 0.01
/**/homeokinetic:
  ros__parameters:
    n_sensors: 2  # the robot's; the controller's size never comes from a message
    n_motors: 2
    eps_c: 0.1
    eps_a: 0.1
    gamma: 0.01
    guidance_start: 60.0
    wait_for_teaching: true
/**/teacher:
  ros__parameters:
    kind: motor_teacher
    pattern: sine
    amplitude: 0.8
    period: 10.0
    switch_time: 180.0
    n_motors: 2
