"""docs/homeokinesis.md transcribed line by line into plain NumPy: the yardstick of
bench_guided.py ("how much faster than the obvious implementation is the kernel?").

Not used by any node or by the runner (the one implementation they share is
gso_controller/_kernel.py); test_spec_numpy.py checks that both agree, so the
benchmark compares like with like. Parameters as HomeokineticParams names them.
"""
from __future__ import annotations

import numpy as np

BUFFER = 10


def pinv(M):
    """The spec's pseudo-inverse (regularised if the plain inverse is not finite)."""
    tall = M.shape[0] > M.shape[1]
    R = M.T @ M if tall else M @ M.T
    with np.errstate(all="ignore"):
        try:
            Ri = np.linalg.inv(R)
        except np.linalg.LinAlgError:
            Ri = np.full_like(R, np.inf)
        if not np.all(np.isfinite(Ri)):
            Ri = np.linalg.inv(R + 1e-8 * np.eye(len(R)))
    return Ri @ M.T if tall else M.T @ Ri


class SpecController:
    def __init__(self, n, m, p):
        self.n, self.m, self.p = n, m, p
        self.C = p.init_feedback_strength * np.eye(m, n)
        self.h = np.zeros(m)
        self.A = np.eye(n, m)
        self.b = np.zeros(n)
        self.S = 0.05 * np.eye(n)
        self.v_avg = np.zeros(n)
        self.xb = np.zeros((BUFFER, n))
        self.yb = np.zeros((BUFFER, m))
        self.t = 0
        self.y_g = None
        self.reward = None

    def set_motor_teaching(self, y_g):
        self.y_g = np.clip(np.asarray(y_g, float), -0.95, 0.95)

    def set_sensor_teaching(self, x_g):
        self.y_g = np.clip(pinv(self.A) @ (np.asarray(x_g, float) - self.b), -0.95, 0.95)

    def set_reward(self, r):
        self.reward = float(r)

    def step(self, x):
        p, t = self.p, self.t
        x = np.asarray(x, float)
        self.xb[t % BUFFER] = x
        y_out = np.tanh(self.C @ (x + p.creativity * self.v_avg) + self.h)
        self.yb[t % BUFFER] = y_out
        if t >= BUFFER and (p.eps_c != 0 or p.eps_a != 0):
            self._learn(self.xb[(t - 1) % BUFFER], self.yb[(t - 1) % BUFFER], x)
        self.t += 1
        self.y_g = self.reward = None
        return y_out

    def _learn(self, x, y_old, x_fut):
        p, A, C, S = self.p, self.A, self.C, self.S
        xi = x_fut - (A @ y_old + self.b + S @ x)
        y = np.tanh(C @ x + self.h)
        gp = 1 - y ** 2
        L = A @ (C * gp[:, None]) + S
        Lp = pinv(L)
        eta = pinv(A) @ xi
        y_hat = y + p.causeaware * eta
        v = Lp @ xi
        chi = Lp.T @ v
        mu = (A.T * gp[:, None]) @ chi
        eps_rel = 2 * p.sense * (mu * (C @ v))
        v_hat = v + p.harmony * x
        self.v_avg += 0.1 * (v - self.v_avg)
        E = 0.1 / (v @ v + 0.001) if p.logarithmic else 1.0
        rho = 1.0 if self.reward is None else np.clip(1 - p.gamma * np.tanh(self.reward),
                                                      0.01, 2)
        if p.eps_a > 0:
            A += np.clip(p.eps_a * np.outer(xi, y_hat), -0.1, 0.1)
            A += np.clip(p.damping * (np.eye(*A.shape) - A) ** 3, -0.1, 0.1)
            if p.extended_model:
                S += np.clip(p.eps_a * np.outer(xi, x) - 10 * p.damping * S, -0.1, 0.1)
            self.b += np.clip(p.eps_a * xi - p.damping * self.b, -0.1, 0.1)
        if p.eps_c > 0:
            rate = E * p.eps_c * rho
            C += np.clip(rate * (np.outer(mu, v_hat) - np.outer(eps_rel * y, x)), -0.05, 0.05)
            C += np.clip(p.damping * (1.2 * np.eye(*C.shape) - C) ** 3, -0.05, 0.05)
            self.h += np.clip(rate * (p.harmony * mu - eps_rel * y), -0.05, 0.05)
            if self.y_g is not None and p.gamma > 0:
                G = A.T @ (Lp.T @ Lp) @ A
                g_delta = G @ ((self.y_g - y_old) * gp)
                C += np.clip(p.gamma * p.eps_c * np.outer(g_delta, x), -0.05, 0.05)
                self.h += np.clip(p.gamma * p.eps_c * g_delta, -0.05, 0.05)
