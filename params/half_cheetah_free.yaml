# A guest body: Gymnasium's half_cheetah.xml, read from the installed gymnasium package (not
# copied here), as any MJCF file runs: robot mjcf + model. Motors: its actuators as
# position servos; sensors: the actuated joints' positions (gso_sim_bridge/mjcf_robot.py).
# No guidance: what homeokinesis alone makes of the body.
/**/scenario:
  ros__parameters:
    title: "HalfCheetah (Gymnasium): planar runner, 6 hinge motors, no guidance"
    figure: [mean_abs_y, displacement_m, mean_abs_v]  # panels: gso_experiments.scenario.FIGURE_ITEMS
    duration: 600.0          # s of simulated time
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
    gamma: 0.0
/**/teacher:
  ros__parameters:
    kind: none
