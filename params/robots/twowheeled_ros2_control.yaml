# A differential-drive robot through ros2_control (README "Running on your robot"):
# joint_state_broadcaster publishes /joint_states (wheel joints among others, any order),
# a forward_command_controller (velocity interfaces of the two wheels) listens on
# /forward_command_controller/commands. Used by robot.launch.yaml and by the test robot
# (tests/ros2_control_robot.py: our MuJoCo TwoWheeled behind that interface).
/**/homeokinetic:
  ros__parameters:
    n_sensors: 2
    n_motors: 2
    sensor_joints: [left_wheel_joint, right_wheel_joint]
    sensor_field: velocity          # rad/s
    sensor_scale: [0.08333333333333333]  # 1 / 12 rad/s: the wheels' top speed reads 1
    sensor_offset: [0.0]
    motor_interface: float64_multi_array
    motor_scale: [12.0]             # y = 1 commands 12 rad/s
    command_reliability: reliable   # as forward_command_controller subscribes
    motor_names: [left_wheel_joint, right_wheel_joint]
    eps_c: 0.1
    eps_a: 0.1
/**/teacher:
  ros__parameters:
    # the teachers that need no simulator: cross_motor_teacher (from the controller's own
    # output) or motor_teacher (from the time; its parameters: pattern, amplitude, period,
    # n_motors)
    kind: cross_motor_teacher
    permutation: [1, 0]
    signs: [1.0, 1.0]
