# Paper Fig. 4: TwoWheeled with motor teaching, the same target for both motors: a sine
# first, later a square wave; teaching on at 60 s with gamma = 0.01. Fig. 4c: 5 min runs.
/**/scenario:
  ros__parameters:
    title: "TwoWheeled, motor teaching"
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
    pattern: schedule
    amplitude: 0.8
    period: 10.0
    switch_time: 180.0
    n_motors: 2
