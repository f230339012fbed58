"""Compiled kernel of the second controller, LpzRobots' InvertMotorNStep (numba, no ROS):
the homeokinetic controller of Martius, Herrmann & Der 2007, the one their reward runs
used. Its equations are written out in docs/homeokinesis.md ("InvertMotorNStep"); this
module is the only place they are implemented. The calling convention, the guidance and
info vectors, the record and the status codes are those of `_kernel` (the Sox kernel), so
that one Python shell (`homeokinesis.Controller`) drives both.

What is implemented is the configuration LpzRobots' 2007 simulation used and the
defaults around it: one step of the learning rule (steps 1), no smoothing and one step of
delay (s4avg 1, s4delay 1), no adaptive rates, no motor noise, no management terms. Left
out: the uniform noise LpzRobots adds to each model-bias update (noiseB, 0.001 by
default: the one random number inside that controller; ours have none).
"""

from __future__ import annotations

import functools
import math

import numba
import numpy as np

from . import _kernel as K
from ._kernel import _all_finite, _clip, _invert, _mm, _mv, _take, pinv_into

BUFFER_SIZE = 50  # x, y, eta ring buffers; learning starts once t > BUFFER_SIZE
PARAM_NAMES = ("eps_c", "eps_a", "gamma", "root_error", "log_error", "factor_b",
               "squash_size", "use_sd")
(P_EPS_C, P_EPS_A, P_GAMMA, P_ROOT, P_LOG, P_FACTOR_B, P_SQUASH,
 P_USE_SD) = range(len(PARAM_NAMES))
SMALL = 0.001  # the regularization of (R R^T)^-1 and of the sensor target's pseudo-inverse
ETA_BOUND = 0.5  # eta is clipped to it
SHIFT_BOUND = 1.0  # the shift (eta + v) and v are clipped to it


@numba.njit(cache=True)
def _offsets(n, m):
    """Offsets of C, h, A, b, SD, the averaged prediction error, the reward factor
    pending, and the x, y, eta buffers in the flat state vector (t is at 0)."""
    o_c = 1
    o_h = o_c + m * n
    o_a = o_h + m
    o_b = o_a + n * m
    o_sd = o_b + n
    o_avg = o_sd + 2 * n * n
    o_rf = o_avg + 1
    o_xb = o_rf + 1
    o_yb = o_xb + BUFFER_SIZE * n
    o_eb = o_yb + BUFFER_SIZE * m
    return o_c, o_h, o_a, o_b, o_sd, o_avg, o_rf, o_xb, o_yb, o_eb


def state_layout(n: int, m: int) -> dict[str, tuple[int, tuple[int, ...]]]:
    shapes = {"t": (1,), "C": (m, n), "h": (m,), "A": (n, m), "b": (n,), "SD": (n, 2 * n),
              "xsi_avg": (1,), "reward_factor": (1,), "x_buf": (BUFFER_SIZE, n),
              "y_buf": (BUFFER_SIZE, m), "eta_buf": (BUFFER_SIZE, m)}
    offsets = (0, *(int(o) for o in _offsets(n, m)))
    layout = {name: (off, shape) for (name, shape), off in zip(shapes.items(), offsets,
                                                                strict=True)}
    layout["size"] = (offsets[-1] + BUFFER_SIZE * m, ())
    return layout


def initial_state(s: np.ndarray, n: int, m: int, init_feedback_strength: float) -> None:
    """C = c0 eye(m, n), A = eye(n, m), averaged prediction error 0.2, the reward factor
    of the first learning step 0 (LpzRobots starts its reinforcefactor at 0 and sets it
    to 1 after each learning step: without a reward the first update of C, h is void)."""
    lay = state_layout(n, m)
    s[:] = 0.0

    def view(name):
        off, shape = lay[name]
        return s[off:off + int(np.prod(shape))].reshape(shape)
    view("C")[:] = init_feedback_strength * np.eye(m, n)
    view("A")[:] = np.eye(n, m)
    view("xsi_avg")[:] = 0.2


@numba.njit(cache=True)
def workspace_size(n, m):
    """The state copy, then the temporaries of _learn (4 n + 11 m + 14 m^2 + n m, counted
    in its order) or of the sensor target's conversion (2 n m + n + m + 3 k^2)."""
    state = _offsets(n, m)[-1] + BUFFER_SIZE * m
    k = max(n, m)
    return state + 4 * n + 11 * m + 14 * m * m + 2 * n * m + 3 * k * k + n + m


@numba.njit(cache=True)
def _error_factor(e, log_bit, root_bit):
    """LpzRobots' calcErrorFactor: 1; the logarithmic error 0.01 / (|e|^2 + 1e-6); the
    root error 0.1 / sqrt(|e|^2 + 1e-6) (root wins if both)."""
    e2 = 0.0
    for i in range(e.shape[0]):
        e2 += e[i] * e[i]
    f = 1.0
    if log_bit:
        f = 0.01 / (e2 + 1e-6)
    if root_bit:
        f = 0.1 / math.sqrt(e2 + 1e-6)
    return f


@numba.njit(cache=True)
def _inverse_plus(out, mat, lam, ws, o):
    """out = (mat + lam I)^-1 for a square mat (scratch: 2 k^2 numbers from ws at o)."""
    k = mat.shape[0]
    flat, o = _take(ws, o, k * k)
    r = flat.reshape((k, k))
    flat, o = _take(ws, o, k * k)
    a = flat.reshape((k, k))
    for i in range(k):
        for j in range(k):
            r[i, j] = mat[i, j] + (lam if i == j else 0.0)
    return _invert(out, a, r)


@numba.njit(cache=True)
def _sensor_target_to_motor(g, A, b, m, ws, o):
    """g's sensor target x_G -> clip(pinv(A) (x_G - b), 0.95) (LpzRobots: pseudoInverse with
    0.001), in place."""
    n = b.shape[0]
    flat, o = _take(ws, o, m * n)
    ap = flat.reshape((m, n))
    pinv_into(ap, A, ws, o + m * n + n + m, SMALL)
    diff, o = _take(ws, o, n)
    for i in range(n):
        diff[i] = g[K.G_TARGET + i] - b[i]
    y_g, o = _take(ws, o, m)
    _mv(y_g, ap, diff)
    for i in range(m):
        g[K.G_TARGET + i] = min(max(y_g[i], -0.95), 0.95)
    g[K.G_KIND] = K.TEACH_MOTOR


@numba.njit(cache=True)
def step(s, p, x, g, y_out, info, ws, trace, row, reward, learn_enabled):
    """One controller step (the Sox kernel's convention, see _kernel.step)."""
    n = x.shape[0]
    m = y_out.shape[0]
    if not _all_finite(x):
        return K.BAD_INPUT
    o_c, o_h, o_a, o_b, o_sd, o_avg, o_rf, o_xb, o_yb, o_eb = _offsets(n, m)
    w, o = _take(ws, 0, s.shape[0])
    w[:] = s
    t = int(w[0])
    slot = t % BUFFER_SIZE
    w[o_xb + slot * n:o_xb + (slot + 1) * n] = x
    for i in range(m):  # y = tanh(C x + h)
        acc = w[o_h + i]
        for j in range(n):
            acc += w[o_c + i * n + j] * x[j]
        y_out[i] = np.tanh(acc)
    w[o_yb + slot * m:o_yb + (slot + 1) * m] = y_out
    info[K.I_LEARNED] = 0.0
    info[K.I_TEACHING_APPLIED] = 0.0
    if reward == reward:  # LpzRobots' setReinforcement: 1 - gamma tanh(r), for this step
        w[o_rf] = min(max(1.0 - p[P_GAMMA] * np.tanh(reward), 0.01), 2.0)
    A = w[o_a:o_a + n * m].reshape((n, m))
    b = w[o_b:o_b + n]
    if g[K.G_KIND] == K.TEACH_SENSOR:  # the target is converted with A, b as they are now
        _sensor_target_to_motor(g, A, b, m, ws, o)
    if learn_enabled and t > BUFFER_SIZE:
        _learn(w, p, g, n, m, t, info, ws, o)
    info[K.I_TARGET_GIVEN] = 1.0 if g[K.G_KIND] == K.TEACH_MOTOR else 0.0
    info[K.I_TARGET:K.I_TARGET + m] = g[K.G_TARGET:K.G_TARGET + m]
    width = n + 2 * m
    if (row + 1) * width <= trace.shape[0]:
        o_r = row * width
        trace[o_r:o_r + n] = x
        trace[o_r + n:o_r + n + m] = y_out
        given = info[K.I_TARGET_GIVEN] != 0.0
        for i in range(m):
            trace[o_r + n + m + i] = g[K.G_TARGET + i] if given else np.nan
    w[0] = t + 1
    g[:] = 0.0
    if not _all_finite(w):
        return K.REJECTED
    s[:] = w
    return K.OK


@numba.njit(cache=True)
def _learn(w, p, g, n, m, t, info, ws, o):
    """calcXsi, calcEtaAndBufferIt, learnController, learnModel of InvertMotorNStep, in this
    order, for the transition (x_(t-1), y_(t-1)) -> x_t (docs/homeokinesis.md)."""
    o_c, o_h, o_a, o_b, o_sd, o_avg, o_rf, o_xb, o_yb, o_eb = _offsets(n, m)
    C = w[o_c:o_c + m * n].reshape((m, n))
    h = w[o_h:o_h + m]
    A = w[o_a:o_a + n * m].reshape((n, m))
    b = w[o_b:o_b + n]
    SD = w[o_sd:o_sd + 2 * n * n].reshape((n, 2 * n))
    cur, prev = t % BUFFER_SIZE, (t - 1) % BUFFER_SIZE
    prev2, prev3 = (t - 2) % BUFFER_SIZE, (t - 3) % BUFFER_SIZE
    x_fut = w[o_xb + cur * n:o_xb + (cur + 1) * n]
    x = w[o_xb + prev * n:o_xb + (prev + 1) * n]
    x_2 = w[o_xb + prev2 * n:o_xb + (prev2 + 1) * n]
    x_3 = w[o_xb + prev3 * n:o_xb + (prev3 + 1) * n]
    y_old = w[o_yb + prev * m:o_yb + (prev + 1) * m]
    eps_c, eps_a, gamma, squash = p[P_EPS_C], p[P_EPS_A], p[P_GAMMA], p[P_SQUASH]
    root_e, log_e = int(p[P_ROOT]), int(p[P_LOG])
    use_sd = p[P_USE_SD] != 0.0

    # xsi = x_t - (A y_(t-1) + b + SD x'), x' = (5 (x - x_-1), 10 (x - 2 x_-1 + x_-2))
    primes, o = _take(ws, o, 2 * n)
    for i in range(n):
        primes[i] = 5.0 * (x[i] - x_2[i])
        primes[n + i] = 10.0 * (x[i] - 2.0 * x_2[i] + x_3[i])
    xsi, o = _take(ws, o, n)
    xsi2 = 0.0
    for i in range(n):
        acc = b[i]
        for j in range(m):
            acc += A[i, j] * y_old[j]
        if use_sd:
            for j in range(2 * n):
                acc += SD[i, j] * primes[j]
        xsi[i] = x_fut[i] - acc
        xsi2 += xsi[i] * xsi[i]

    # eta = clip((A^T A)^-1 A^T xsi, 0.5), buffered for step t-1
    flat, o = _take(ws, o, m * m)
    ata = _mm(flat.reshape((m, m)), A.T, A)
    flat, o = _take(ws, o, m * m)
    ata_inv = _inverse_plus(flat.reshape((m, m)), ata, 0.0, ws, o + 2 * m * m)
    o += 2 * m * m
    atx, o = _take(ws, o, m)
    _mv(atx, A.T, xsi)
    eta = w[o_eb + prev * m:o_eb + (prev + 1) * m]
    _mv(eta, ata_inv, atx)
    for i in range(m):
        eta[i] = _clip(eta[i], ETA_BOUND)

    # controller (one step): shift = clip(tanh(eta), 1); Z = clip(z, 3) + shift;
    # g' = 1 - tanh(Z)^2; g''/g' = -2 tanh(Z); zeta = shift / g'; R = C A;
    # chi = (R R^T + 0.001 I)^-1 zeta; v = clip(R^T chi, 1); rho = -(g''/g') chi zeta
    z, o = _take(ws, o, m)
    _mv(z, C, x)
    gp, o = _take(ws, o, m)
    g2, o = _take(ws, o, m)
    zeta, o = _take(ws, o, m)
    for i in range(m):
        z[i] += h[i]
        shift = _clip(np.tanh(eta[i]), SHIFT_BOUND)
        big = _clip(z[i], 3.0) + _clip(shift, 1.0)
        th = np.tanh(big)
        gp[i] = 1.0 - th * th
        g2[i] = -2.0 * th
        zeta[i] = shift / gp[i]
    flat, o = _take(ws, o, m * m)
    R = _mm(flat.reshape((m, m)), C, A)
    flat, o = _take(ws, o, m * m)
    rrt = _mm(flat.reshape((m, m)), R, R.T)
    flat, o = _take(ws, o, m * m)
    rrt_inv = _inverse_plus(flat.reshape((m, m)), rrt, SMALL, ws, o)
    o += 2 * m * m
    chi, o = _take(ws, o, m)
    _mv(chi, rrt_inv, zeta)
    v, o = _take(ws, o, m)
    _mv(v, R.T, chi)
    v2 = 0.0
    for i in range(m):
        v[i] = _clip(v[i], SHIFT_BOUND)
        v2 += v[i] * v[i]
    rho, o = _take(ws, o, m)
    for i in range(m):
        rho[i] = -(g2[i] * chi[i] * zeta[i])
    av, o = _take(ws, o, n)  # A v: (chi v^T A^T)_ij = chi_i (A v)_j
    _mv(av, A, v)
    ef = _error_factor(v, log_e & 1, root_e & 1) * w[o_rf]
    w[o_rf] = 1.0  # the reward factor is for one learning step
    flat, o = _take(ws, o, m * n)
    dC = flat.reshape((m, n))
    dh, o = _take(ws, o, m)
    for i in range(m):
        for j in range(n):
            dC[i, j] = (chi[i] * av[j] - rho[i] * x[j]) * eps_c * ef
        dh[i] = -rho[i] * eps_c * ef
    if g[K.G_KIND] == K.TEACH_MOTOR and gamma > 0.0:
        # teaching: (L L^T + 0.001 I)^-1 ((y_G - y) g') with L = R & g' (rows scaled)
        flat, o = _take(ws, o, m * m)
        lg = flat.reshape((m, m))
        for i in range(m):
            for j in range(m):
                lg[i, j] = R[i, j] * gp[i]
        flat, o = _take(ws, o, m * m)
        llt = _mm(flat.reshape((m, m)), lg, lg.T)
        flat, o = _take(ws, o, m * m)
        llt_inv = _inverse_plus(flat.reshape((m, m)), llt, SMALL, ws, o)
        o += 2 * m * m
        delta, o = _take(ws, o, m)
        err2 = 0.0
        for i in range(m):
            e = g[K.G_TARGET + i] - y_old[i]
            delta[i] = e * gp[i]
            err2 += e * e
        ld, o = _take(ws, o, m)
        _mv(ld, llt_inv, delta)
        for i in range(m):
            for j in range(n):
                dC[i, j] += ld[i] * x[j] * gamma * eps_c
            dh[i] += ld[i] * gamma * eps_c
        info[K.I_TEACHING] = err2
        info[K.I_TEACHING_APPLIED] = 1.0
    for i in range(m):
        for j in range(n):
            C[i, j] += _clip(dC[i, j], squash)
        h[i] += _clip(dh[i], 10.0 * squash)

    # model: not while the prediction error is over 5 times its long-term average ("pain")
    w[o_avg] = 0.999 * w[o_avg] + 0.001 * xsi2
    if xsi2 <= 5.0 * w[o_avg]:
        ef = _error_factor(xsi, log_e & 2, root_e & 2)
        for i in range(n):
            for j in range(m):
                A[i, j] += _clip(xsi[i] * y_old[j] * eps_a * ef, squash)
            if use_sd:
                for j in range(2 * n):
                    SD[i, j] += _clip(xsi[i] * primes[j] * eps_a * ef, squash)
            b[i] += _clip(xsi[i] * eps_a * p[P_FACTOR_B] * ef, squash)
    info[K.I_PREDICTION] = xsi2
    info[K.I_POSTDICTION] = v2
    info[K.I_LEARNED] = 1.0


_VEC = numba.float64[::1]


@functools.cache
def entry_points() -> tuple:
    """(step, set_motor_target, set_sensor_target) without numba's type dispatch."""
    return (step.compile((_VEC,) * 8 + (numba.intp, numba.float64, numba.boolean)),
            K.set_motor_target.compile((_VEC, _VEC)),
            K.set_sensor_target.compile((_VEC, _VEC)))
