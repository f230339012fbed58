"""Why the MuJoCo TwoWheeled stops under cross-motor teaching where the ODE one drives on
(docs/results.md, Fig. 6), one change at a time. Does MuJoCo's TwoWheeled stop under cross-motor
teaching because its wheels reach only ~91 % of a small command? Change one thing at a
time: (a) the sensor reading divided by the measured small-command gain (the controller
sees the command it gave), (b) the velocity servo's kv 20 -> 200 (the wheels reach it:
0.990 of a command of 0.02-0.2 instead of 0.907-0.963; kv 1000 is unstable at 1 ms).
The model is not changed here.

    source ros_ws/activate && python scripts/wheel_gain_test.py none|sensor|kv
"""
import sys

import numpy as np

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario
from gso_sim_bridge import mujoco_robots

variant = sys.argv[1]
if variant == "sensor":
    cls = mujoco_robots.MujocoTwoWheeled
    orig = cls.clean_sensors
    cls.clean_sensors = lambda self: orig(self) / 0.907
elif variant == "kv":
    cls = mujoco_robots.MujocoTwoWheeled
    conf = cls._configure
    def c2(self, model):
        conf(self, model)
        for a in range(model.nu):
            model.actuator_gainprm[a, 0] = 200.0
            model.actuator_biasprm[a, 2] = -200.0
    cls._configure = c2
sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=5)
for g in (0.0, 0.03, 0.1):
    v = [run(sc.with_overrides(gamma=g, seed=s), record=False).summary["mean_abs_v"]
         for s in range(3)]
    print(variant, g, f"{np.mean(v):.3f} ± {np.std(v):.3f}")
