# Probe (not a 2007 protocol): the speed reward with its neutral point at our unrewarded
# ball's median speed (6 m/s) instead of 4 m/s, so that slow rolling is punished as in 2007.
# gamma 0.99 as in 2007; guidance from minute 5, measured from minute 5.
/**/scenario:
  ros__parameters:
    teacher: reward_teacher
    duration: 1800.0
    measure_from: 300.0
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
    gamma: 0.99
    guidance_start: 300.0
    wait_for_teaching: true
/**/reward_teacher:
  ros__parameters:
    kind: speed
    speed_reference: 6.0
    spin_reference: 3.0
    scale: 1.0
