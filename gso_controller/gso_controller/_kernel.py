"""Compiled kernel of the homeokinetic controller (numba, no ROS).

This module is the *only* place where the homeokinetic equations of
`docs/homeokinesis.md` are implemented. `homeokinesis.Homeokinetic` owns the
state and calls into it; every node and the in-process runner go through that
class.

Why a flat state vector: a numba call costs roughly 100-300 ns per array
argument for type dispatch, so the whole controller state (C, h, A, b, S,
v_avg, ring buffers, step counter) lives in one float64 vector `s` and the
kernel takes views into it. The step is computed on a scratch copy and only
committed when every number is finite, which is how a step that would turn
the state non-finite is rejected without touching the learned state.
"""

from __future__ import annotations

import functools

import numba
import numpy as np

BUFFER_SIZE = 10  # ring buffer length of the reference implementation

# parameter vector layout: the controller parameters (homeokinesis.PARAM_SPECS) the
# kernel reads, in this order (HomeokineticParams.as_vector fills it by name)
PARAM_NAMES = ("eps_c", "eps_a", "gamma", "sense", "creativity", "harmony", "causeaware",
               "damping", "logarithmic", "extended_model")
(P_EPS_C, P_EPS_A, P_GAMMA, P_SENSE, P_CREATIVITY, P_HARMONY, P_CAUSEAWARE, P_DAMPING,
 P_LOGARITHMIC, P_EXTENDED) = range(len(PARAM_NAMES))
N_PARAMS = len(PARAM_NAMES)

# guidance vector layout: [kind, has_reward, reward, target (max(n, m))...]
G_KIND, G_HAS_REWARD, G_REWARD, G_TARGET = 0, 1, 2, 3
TEACH_NONE, TEACH_MOTOR, TEACH_SENSOR = 0, 1, 2  # a sensor target is converted in the step

# info vector layout (errors of the last learning step; then the motor target the step
# was given, m values, valid if I_TARGET_GIVEN): size N_INFO + m
I_PREDICTION, I_POSTDICTION, I_TEACHING, I_TEACHING_APPLIED, I_LEARNED, I_TARGET_GIVEN = range(6)
I_TARGET = N_INFO = 6

# kernel status codes
OK, BAD_INPUT, REJECTED = 0, 1, 2


@numba.njit(cache=True)
def _offsets(n, m):
    """Offsets of C, h, A, b, S, v_avg, x_buf, y_buf in the flat state vector (t is at
    0): the one definition of the layout (state_layout adds the shapes)."""
    o_c = 1
    o_h = o_c + m * n
    o_a = o_h + m
    o_b = o_a + n * m
    o_s = o_b + n
    o_v = o_s + n * n
    o_xb = o_v + n
    o_yb = o_xb + BUFFER_SIZE * n
    return o_c, o_h, o_a, o_b, o_s, o_v, o_xb, o_yb


def state_layout(n: int, m: int) -> dict[str, tuple[int, tuple[int, ...]]]:
    """Offset and shape of every block of the flat state vector, and its size."""
    shapes = {"t": (1,), "C": (m, n), "h": (m,), "A": (n, m), "b": (n,), "S": (n, n),
              "v_avg": (n,), "x_buf": (BUFFER_SIZE, n), "y_buf": (BUFFER_SIZE, m)}
    offsets = (0, *(int(o) for o in _offsets(n, m)))
    layout = {name: (off, shape) for (name, shape), off in zip(shapes.items(), offsets,
                                                                strict=True)}
    layout["size"] = (offsets[-1] + BUFFER_SIZE * m, ())
    return layout


@numba.njit(cache=True)
def _mm(a, b):
    """Matrix product with plain loops: for these tiny matrices this beats a
    BLAS call, and summation runs in index order."""
    p, q = a.shape
    r = b.shape[1]
    out = np.zeros((p, r))
    for i in range(p):
        for k in range(q):
            aik = a[i, k]
            for j in range(r):
                out[i, j] += aik * b[k, j]
    return out


@numba.njit(cache=True)
def _mv(a, x):
    """Matrix-vector product with plain loops."""
    p, q = a.shape
    out = np.zeros(p)
    for i in range(p):
        acc = 0.0
        for k in range(q):
            acc += a[i, k] * x[k]
        out[i] = acc
    return out


@numba.njit(cache=True)
def _invert(r):
    """Gauss-Jordan inverse with partial pivoting; a singular matrix yields
    non-finite entries (division by a zero pivot), which `pinv` detects."""
    k = r.shape[0]
    a = r.copy()
    inv = np.eye(k)
    for col in range(k):
        piv = col
        best = abs(a[col, col])
        for row in range(col + 1, k):
            if abs(a[row, col]) > best:
                best = abs(a[row, col])
                piv = row
        if piv != col:
            for j in range(k):
                tmp = a[col, j]
                a[col, j] = a[piv, j]
                a[piv, j] = tmp
                tmp = inv[col, j]
                inv[col, j] = inv[piv, j]
                inv[piv, j] = tmp
        d = a[col, col]
        for j in range(k):
            a[col, j] = a[col, j] / d
            inv[col, j] = inv[col, j] / d
        for row in range(k):
            if row != col:
                f = a[row, col]
                if f != 0.0:
                    for j in range(k):
                        a[row, j] -= f * a[col, j]
                        inv[row, j] -= f * inv[col, j]
    return inv


@numba.njit(cache=True)
def _all_finite(a):
    for v in a.ravel():
        if not np.isfinite(v):
            return False
    return True


@numba.njit(cache=True)
def pinv(mat):
    """Pseudo-inverse exactly as the spec defines it (p x q matrix)."""
    p, q = mat.shape
    tall = p > q
    r = _mm(mat.T, mat) if tall else _mm(mat, mat.T)
    rinv = _invert(r)
    if not _all_finite(rinv):
        rinv = _invert(r + 1e-8 * np.eye(r.shape[0]))
    return _mm(rinv, mat.T) if tall else _mm(mat.T, rinv)


@numba.njit(cache=True)
def set_motor_target(g, y_target):
    """Motor teaching for the next step: g's target = clip(y_target, 0.95). Returns
    False, g untouched, if y_target is not finite."""
    if not _all_finite(y_target):
        return False
    for i in range(y_target.shape[0]):
        g[G_TARGET + i] = min(max(y_target[i], -0.95), 0.95)
    g[G_KIND] = TEACH_MOTOR
    return True


@numba.njit(cache=True)
def set_sensor_target(g, x_target):
    """Distal teaching for the next step: the step turns x_G into the motor target
    y_G = clip(A+ (x_G - b), 0.95) with its A, b (the A+ it computes anyway). Returns
    False, g untouched, if x_G is not finite."""
    if not _all_finite(x_target):
        return False
    for i in range(x_target.shape[0]):
        g[G_TARGET + i] = x_target[i]
    g[G_KIND] = TEACH_SENSOR
    return True


@numba.njit(cache=True)
def _sensor_target_to_motor(g, ap, b, m):
    """g's sensor target x_G -> motor target clip(ap (x_G - b), 0.95), in place."""
    n = b.shape[0]
    y_g = _mv(ap, g[G_TARGET:G_TARGET + n] - b)
    for i in range(m):
        g[G_TARGET + i] = min(max(y_g[i], -0.95), 0.95)
    g[G_KIND] = TEACH_MOTOR


@numba.njit(cache=True)
def _output_into(y, s, n, m, x, creativity):
    """y = tanh(C (x + creativity v_avg) + h) with the current C, h (in place)."""
    o_c, o_h, _, _, _, o_v, _, _ = _offsets(n, m)
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += s[o_c + i * n + j] * (x[j] + creativity * s[o_v + j])
        y[i] = np.tanh(acc + s[o_h + i])


@numba.njit(cache=True)
def step(s, p, x, g, y_out, info, learn_enabled):
    """One controller step. Returns OK, BAD_INPUT (s untouched) or REJECTED
    (the update would be non-finite: s untouched, y_out still the answer)."""
    n = x.shape[0]
    m = y_out.shape[0]
    if not _all_finite(x):
        return BAD_INPUT
    o_c, o_h, o_a, o_b, o_s, o_v, o_xb, o_yb = _offsets(n, m)
    w = s.copy()  # scratch: committed only if everything stays finite
    t = int(w[0])
    slot = t % BUFFER_SIZE
    w[o_xb + slot * n:o_xb + (slot + 1) * n] = x
    _output_into(y_out, w, n, m, x, p[P_CREATIVITY])
    w[o_yb + slot * m:o_yb + (slot + 1) * m] = y_out
    info[I_LEARNED] = 0.0
    info[I_TEACHING_APPLIED] = 0.0
    eps_c = p[P_EPS_C]
    eps_a = p[P_EPS_A]
    if learn_enabled and t >= BUFFER_SIZE and (eps_c != 0.0 or eps_a != 0.0):
        _learn(w, p, g, n, m, t, info)  # converts a sensor target with its own A+
    elif g[G_KIND] == TEACH_SENSOR:
        _sensor_target_to_motor(g, pinv(w[o_a:o_a + n * m].reshape((n, m))),
                                w[o_b:o_b + n], m)
    info[I_TARGET_GIVEN] = 1.0 if g[G_KIND] == TEACH_MOTOR else 0.0
    info[I_TARGET:I_TARGET + m] = g[G_TARGET:G_TARGET + m]
    w[0] = t + 1
    g[:] = 0.0  # guidance is for one step only, used or not
    if not _all_finite(w):
        return REJECTED
    s[:] = w
    return OK


@numba.njit(cache=True)
def _clip(v, bound):
    if v > bound:
        return bound
    if v < -bound:
        return -bound
    return v  # NaN passes through and makes the step rejected


# --- the learning step, one helper per line group of docs/homeokinesis.md ---------------

@numba.njit(cache=True)
def _prediction_error(xi, A, b, S, x, y_old, x_fut):
    """xi = x_fut - (A y_old + b + S x)  (into xi)"""
    n, m = A.shape
    for i in range(n):  # (fused: no temporaries for A y_old and S x)
        ay = 0.0
        for j in range(m):
            ay += A[i, j] * y_old[j]
        sx = 0.0
        for j in range(n):
            sx += S[i, j] * x[j]
        xi[i] = x_fut[i] - ((ay + b[i]) + sx)


@numba.njit(cache=True)
def _recomputed_output(y, gp, C, h, x):
    """z = C x + h, y = tanh(z), g' = 1 - y^2 with the current C, h  (into y, gp)"""
    m, n = C.shape
    for i in range(m):  # (fused: no temporary for C x)
        acc = 0.0
        for j in range(n):
            acc += C[i, j] * x[j]
        th = np.tanh(acc + h[i])
        y[i] = th
        gp[i] = 1.0 - th * th


@numba.njit(cache=True)
def _jacobian(L, A, C, gp, S):
    """L = A (C & g') + S  (into L)"""
    n, m = A.shape
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for k in range(m):
                acc += A[i, k] * (C[k, j] * gp[k])
            L[i, j] = acc + S[i, j]


@numba.njit(cache=True)
def _postdiction(mu, epsrel, v, chi, A, C, gp, sense):
    """with v = L+ xi, chi = L+^T v: mu = (A^T & g') chi; eps_rel = 2 sense (mu (.) (C v))
    (into mu, epsrel)"""
    n, m = A.shape
    for i in range(m):
        acc = 0.0
        for j in range(n):
            acc += A[j, i] * chi[j]
        mu[i] = gp[i] * acc
        cv = 0.0
        for j in range(n):
            cv += C[i, j] * v[j]
        epsrel[i] = 2.0 * sense * (mu[i] * cv)


@numba.njit(cache=True)
def _model_update(A, b, S, xi, x, y, eta, eps_a, damping, causeaware, extended):
    """A += clip(eps_a xi y_hat^T, 0.1), y_hat = y + causeaware eta;
    A += clip(damping (A_native - A)^3, 0.1); S += clip(eps_a xi x^T - 10 damping S, 0.1);
    b += clip(eps_a xi - damping b, 0.1)"""
    n, m = A.shape
    for i in range(n):
        for j in range(m):
            A[i, j] += _clip(eps_a * xi[i] * (y[j] + causeaware * eta[j]), 0.1)
    for i in range(n):  # damping toward A_native, with the A just updated
        for j in range(m):
            d = (1.0 if i == j else 0.0) - A[i, j]
            A[i, j] += _clip(damping * (d * d * d), 0.1)
    if extended:
        for i in range(n):
            for j in range(n):
                S[i, j] += _clip(eps_a * xi[i] * x[j] - 10.0 * damping * S[i, j], 0.1)
    for i in range(n):
        b[i] += _clip(eps_a * xi[i] - damping * b[i], 0.1)


@numba.njit(cache=True)
def _controller_update(C, h, mu, v, x, y, epsrel, rate, harmony, damping):
    """C += clip(rate (mu v_hat^T - (eps_rel (.) y) x^T), 0.05), v_hat = v + harmony x;
    C += clip(damping (C_native - C)^3, 0.05); h += clip(rate (harmony mu - eps_rel (.) y))"""
    m, n = C.shape
    for i in range(m):
        ey = epsrel[i] * y[i]
        for j in range(n):
            C[i, j] += _clip(rate * (mu[i] * (v[j] + harmony * x[j]) - ey * x[j]), 0.05)
        for j in range(n):
            d = (1.2 if i == j else 0.0) - C[i, j]
            C[i, j] += _clip(damping * (d * d * d), 0.05)
        h[i] += _clip(rate * (harmony * mu[i] - ey), 0.05)


@numba.njit(cache=True)
def _teaching_update(C, h, Lp, A, y_g, y_old, gp, x, gamma, eps_c):
    """delta = (y_G - y_old) (.) g'; G = A^T (L+^T L+) A (natural gradient, Box 2, with
    the A just updated); C += clip(gamma eps_c (G delta) x^T, 0.05),
    h += clip(gamma eps_c G delta, 0.05). Returns |y_G - y_old|^2."""
    m, n = C.shape
    lpa = _mm(Lp, A)
    delta = np.empty(m)
    err2 = 0.0
    for i in range(m):
        e = y_g[i] - y_old[i]
        delta[i] = e * gp[i]
        err2 += e * e
    lpad = _mv(lpa, delta)
    for i in range(m):
        md = 0.0
        for k in range(n):
            md += lpa[k, i] * lpad[k]
        for j in range(n):
            C[i, j] += _clip(gamma * eps_c * md * x[j], 0.05)
        h[i] += _clip(gamma * eps_c * md, 0.05)
    return err2


@numba.njit(cache=True)
def _learn(w, p, g, n, m, t, info):
    """Learning from the transition (x, y_old) -> x_fut: docs/homeokinesis.md, "One
    call of step(x)", in its order."""
    o_c, o_h, o_a, o_b, o_s, o_v, o_xb, o_yb = _offsets(n, m)
    C = w[o_c:o_c + m * n].reshape((m, n))  # views into the scratch state
    h = w[o_h:o_h + m]
    A = w[o_a:o_a + n * m].reshape((n, m))
    b = w[o_b:o_b + n]
    S = w[o_s:o_s + n * n].reshape((n, n))
    v_avg = w[o_v:o_v + n]
    prev = (t - 1) % BUFFER_SIZE
    cur = t % BUFFER_SIZE
    x = w[o_xb + prev * n:o_xb + (prev + 1) * n]  # input of the previous step
    y_old = w[o_yb + prev * m:o_yb + (prev + 1) * m]  # output given then
    x_fut = w[o_xb + cur * n:o_xb + (cur + 1) * n]  # the input that followed
    eps_c, eps_a, gamma = p[P_EPS_C], p[P_EPS_A], p[P_GAMMA]

    xi = np.empty(n)  # prediction error
    _prediction_error(xi, A, b, S, x, y_old, x_fut)
    y = np.empty(m)  # output recomputed with the current C, h
    gp = np.empty(m)  # g'(z)
    _recomputed_output(y, gp, C, h, x)
    L = np.empty((n, n))  # Jacobian of the sensorimotor loop
    _jacobian(L, A, C, gp, S)
    Ap = pinv(A)
    if g[G_KIND] == TEACH_SENSOR:  # distal teaching, with A, b before this step's update
        _sensor_target_to_motor(g, Ap, b, m)
    Lp = pinv(L)
    v = _mv(Lp, xi)  # postdiction error
    chi = _mv(Lp.T, v)
    mu = np.empty(m)
    epsrel = np.empty(m)
    _postdiction(mu, epsrel, v, chi, A, C, gp, p[P_SENSE])
    v2 = 0.0
    xi2 = 0.0
    for i in range(n):  # v_avg += 0.1 (v - v_avg); |v|^2, |xi|^2
        v_avg[i] += 0.1 * (v[i] - v_avg[i])
        v2 += v[i] * v[i]
        xi2 += xi[i] * xi[i]
    ee = 0.1 / (v2 + 0.001) if p[P_LOGARITHMIC] != 0.0 else 1.0
    rho = 1.0  # reward factor: clip(1 - gamma tanh(r), 0.01, 2)
    if g[G_HAS_REWARD] != 0.0:
        rho = min(max(1.0 - gamma * np.tanh(g[G_REWARD]), 0.01), 2.0)
    info[I_PREDICTION] = xi2
    info[I_POSTDICTION] = v2
    info[I_LEARNED] = 1.0

    if eps_a > 0.0:
        _model_update(A, b, S, xi, x, y, _mv(Ap, xi), eps_a, p[P_DAMPING],
                      p[P_CAUSEAWARE], p[P_EXTENDED] != 0.0)
    if eps_c > 0.0:
        _controller_update(C, h, mu, v, x, y, epsrel, ee * eps_c * rho, p[P_HARMONY],
                           p[P_DAMPING])
        if g[G_KIND] == TEACH_MOTOR and gamma > 0.0:
            info[I_TEACHING] = _teaching_update(C, h, Lp, A, g[G_TARGET:G_TARGET + m],
                                                y_old, gp, x, gamma, eps_c)
            info[I_TEACHING_APPLIED] = 1.0


# --- entry points without numba's type dispatch ------------------------------------------
# Calling a numba function from Python first works out its argument types, which costs
# about 1 us per call in a simulation loop (the caches are cold after each physics step):
# as much as a tenth of the controller step. The compiled function itself is callable
# directly, but it does NOT check its arguments: it reads them as the types it was
# compiled for. The controller calls these only with the float64 C-contiguous vectors it
# owns and with input vectors `Homeokinetic._shaped` has made exactly that.

_VEC = numba.float64[::1]


@functools.cache
def entry_points() -> tuple:
    """(step, set_motor_target, set_sensor_target), compiled or loaded from the cache."""
    return (step.compile((_VEC,) * 6 + (numba.boolean,)),
            set_motor_target.compile((_VEC, _VEC)),
            set_sensor_target.compile((_VEC, _VEC)))
