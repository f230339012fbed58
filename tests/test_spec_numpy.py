"""The plain NumPy transcription of the spec (the benchmark's yardstick) and the
compiled kernel compute the same controller, with every kind of guidance."""
import numpy as np
import pytest
from spec_numpy import SpecController

from gso_controller.homeokinesis import Homeokinetic, HomeokineticParams

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)


@pytest.mark.parametrize("kind", ["none", "motor", "sensor", "reward"])
def test_numpy_transcription_and_kernel_agree_to_round_off(kind):
    p = HomeokineticParams(gamma=0.3, eps_c=0.1, eps_a=0.1)
    ker, ref = Homeokinetic(3, 3, p), SpecController(3, 3, p)
    rng = np.random.default_rng(4)
    x = np.zeros(3)
    worst = 0.0
    for k in range(800):
        target = np.array([np.sin(k / 20), 0.5, -0.3])
        for c in (ker, ref):
            if kind == "motor":
                c.set_motor_teaching(target)
            elif kind == "sensor":
                c.set_sensor_teaching(target)
            elif kind == "reward":
                c.set_reward(np.sin(k / 50))
        y1, y2 = ker.step(x), ref.step(x)
        worst = max(worst, np.max(np.abs(y1 - y2)), np.max(np.abs(ker.C - ref.C)))
        x = 0.8 * y1 + 0.05 * rng.uniform(-1, 1, 3)  # a toy closed loop
    assert np.max(np.abs(ker.C - np.eye(3))) > 0.05  # it learned something
    assert worst < 1e-9, worst
