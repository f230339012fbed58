"""Compiled kernel of the homeokinetic controller (numba, no ROS).

This module is the *only* place where the homeokinetic equations of
`docs/homeokinesis.md` are implemented. `homeokinesis.Homeokinetic` owns the
state and calls into it; every node and the in-process runner go through that
class.

Why a flat state vector: a numba call costs roughly 100-300 ns per array
argument for type dispatch, so the whole controller state (C, h, A, b, S,
v_avg, ring buffers, step counter) lives in one float64 vector `s` and the
kernel takes views into it (and the controller calls the compiled entry points
without type dispatch: `entry_points` at the end). The step is computed on a
scratch copy and only committed when every number is finite, which is how a step
that would turn the state non-finite is rejected without touching the learned
state. Nothing is allocated per step: the scratch copy and every temporary are
views into one workspace vector the controller allocates once.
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

# guidance vector layout: [kind, target (max(n, m))...] (a reward is a scalar argument)
G_KIND, G_TARGET = 0, 1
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
def _mm(out, a, b):
    """out = a b with plain loops (into out, (p, r)): for these tiny matrices this beats
    a BLAS call, and summation runs in index order."""
    p, q = a.shape
    r = b.shape[1]
    for i in range(p):
        for j in range(r):
            out[i, j] = 0.0
    for i in range(p):
        for k in range(q):
            aik = a[i, k]
            for j in range(r):
                out[i, j] += aik * b[k, j]
    return out


@numba.njit(cache=True)
def _mv(out, a, x):
    """out = a x with plain loops (into out, (p,))."""
    p, q = a.shape
    for i in range(p):
        acc = 0.0
        for k in range(q):
            acc += a[i, k] * x[k]
        out[i] = acc
    return out


@numba.njit(cache=True)
def _invert(inv, a, r):
    """inv = r^-1 by Gauss-Jordan with partial pivoting (a: scratch of r's shape); a
    singular matrix yields non-finite entries (division by a zero pivot), which `pinv`
    detects."""
    k = r.shape[0]
    for i in range(k):
        for j in range(k):
            a[i, j] = r[i, j]
            inv[i, j] = 1.0 if i == j else 0.0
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
def _take(ws, o, size):
    """The next `size` numbers of the workspace ws from offset o, and the offset after."""
    return ws[o:o + size], o + size


@numba.njit(cache=True)
def pinv_into(out, mat, ws, o, lam=1e-8):
    """out = the pseudo-inverse of mat (p x q) exactly as the spec defines it (lam: the
    regularization added when the plain inverse is not finite); scratch from the
    workspace ws at offset o (3 min(p, q)^2 numbers)."""
    p, q = mat.shape
    tall = p > q
    k = q if tall else p
    flat, o = _take(ws, o, k * k)
    r = flat.reshape((k, k))
    flat, o = _take(ws, o, k * k)
    a = flat.reshape((k, k))
    flat, o = _take(ws, o, k * k)
    rinv = flat.reshape((k, k))
    if tall:
        _mm(r, mat.T, mat)
    else:
        _mm(r, mat, mat.T)
    _invert(rinv, a, r)
    if not _all_finite(rinv):
        for i in range(k):
            for j in range(k):
                r[i, j] = r[i, j] + (lam if i == j else 0.0)
        _invert(rinv, a, r)
    return _mm(out, rinv, mat.T) if tall else _mm(out, mat.T, rinv)


@numba.njit(cache=True)
def workspace_size(n, m):
    """Numbers of scratch one step needs (Homeokinetic allocates them once): the state
    copy, the temporaries of the learning step, the pinv scratch."""
    o_c, o_h, o_a, o_b, o_s, o_v, o_xb, o_yb = _offsets(n, m)
    state = o_yb + BUFFER_SIZE * m
    k = max(n, m)  # temporaries of _learn, then scratch for pinv (the largest user)
    return state + 3 * n + 5 * m + 2 * n * n + m * n + 3 * k * k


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
def _sensor_target_to_motor(g, ap, b, m, ws, o):
    """g's sensor target x_G -> motor target clip(ap (x_G - b), 0.95), in place
    (scratch from ws at offset o: n + m numbers)."""
    n = b.shape[0]
    diff, o = _take(ws, o, n)
    for i in range(n):
        diff[i] = g[G_TARGET + i] - b[i]
    y_g, o = _take(ws, o, m)
    _mv(y_g, ap, diff)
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
def step(s, p, x, g, y_out, info, ws, trace, row, reward, learn_enabled):
    """One controller step. Returns OK, BAD_INPUT (s untouched) or REJECTED
    (the update would be non-finite: s untouched, y_out still the answer).
    ws: scratch of workspace_size(n, m) numbers (nothing is allocated per step).
    trace: flat (T, n + 2 m) record; unless BAD_INPUT, row `row` (if there is one) gets
    x, y and the motor target the step was given (NaN: none).
    reward: this step's reward r, NaN for none."""
    n = x.shape[0]
    m = y_out.shape[0]
    if not _all_finite(x):
        return BAD_INPUT
    o_c, o_h, o_a, o_b, o_s, o_v, o_xb, o_yb = _offsets(n, m)
    w, o = _take(ws, 0, s.shape[0])  # scratch state: committed only if all stays finite
    w[:] = s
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
        _learn(w, p, g, reward, n, m, t, info, ws, o)  # converts a sensor target with its A+
    elif g[G_KIND] == TEACH_SENSOR:
        flat, o2 = _take(ws, o, m * n)
        ap = flat.reshape((m, n))
        pinv_into(ap, w[o_a:o_a + n * m].reshape((n, m)), ws, o2)
        _sensor_target_to_motor(g, ap, w[o_b:o_b + n], m, ws, o2)
    info[I_TARGET_GIVEN] = 1.0 if g[G_KIND] == TEACH_MOTOR else 0.0
    info[I_TARGET:I_TARGET + m] = g[G_TARGET:G_TARGET + m]
    width = n + 2 * m
    if (row + 1) * width <= trace.shape[0]:
        o_r = row * width
        trace[o_r:o_r + n] = x
        trace[o_r + n:o_r + n + m] = y_out
        given = info[I_TARGET_GIVEN] != 0.0
        for i in range(m):
            trace[o_r + n + m + i] = g[G_TARGET + i] if given else np.nan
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
def _mu_and_epsrel(mu, epsrel, v, chi, A, C, gp, sense):
    """The controller gradient's two vectors (docs/homeokinesis.md), from the postdiction
    error v = L+ xi and chi = L+^T v: mu = (A^T & g') chi, eps_rel = 2 sense (mu (.) (C v))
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
def _teaching_update(C, h, Lp, A, y_g, y_old, gp, x, gamma, eps_c, ws, o):
    """delta = (y_G - y_old) (.) g'; G = A^T (L+^T L+) A (natural gradient, Box 2, with
    the A just updated); C += clip(gamma eps_c (G delta) x^T, 0.05),
    h += clip(gamma eps_c G delta, 0.05). Returns |y_G - y_old|^2.
    (Scratch from ws at offset o: n m + n + m numbers.)"""
    m, n = C.shape
    flat, o = _take(ws, o, n * m)
    lpa = _mm(flat.reshape((n, m)), Lp, A)
    delta, o = _take(ws, o, m)
    err2 = 0.0
    for i in range(m):
        e = y_g[i] - y_old[i]
        delta[i] = e * gp[i]
        err2 += e * e
    lpad, o = _take(ws, o, n)
    _mv(lpad, lpa, delta)
    for i in range(m):
        md = 0.0
        for k in range(n):
            md += lpa[k, i] * lpad[k]
        for j in range(n):
            C[i, j] += _clip(gamma * eps_c * md * x[j], 0.05)
        h[i] += _clip(gamma * eps_c * md, 0.05)
    return err2


@numba.njit(cache=True)
def _learn(w, p, g, reward, n, m, t, info, ws, o):
    """Learning from the transition (x, y_old) -> x_fut: docs/homeokinesis.md, "One
    call of step(x)", in its order. Temporaries from the workspace ws at offset o."""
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

    xi, o = _take(ws, o, n)  # prediction error
    _prediction_error(xi, A, b, S, x, y_old, x_fut)
    y, o = _take(ws, o, m)  # output recomputed with the current C, h
    gp, o = _take(ws, o, m)  # g'(z)
    _recomputed_output(y, gp, C, h, x)
    flat, o = _take(ws, o, n * n)
    L = flat.reshape((n, n))  # Jacobian of the sensorimotor loop
    _jacobian(L, A, C, gp, S)
    flat, o = _take(ws, o, m * n)
    Ap = flat.reshape((m, n))
    flat, o = _take(ws, o, n * n)
    Lp = flat.reshape((n, n))
    v, o = _take(ws, o, n)
    chi, o = _take(ws, o, n)
    mu, o = _take(ws, o, m)
    epsrel, o = _take(ws, o, m)
    eta, o = _take(ws, o, m)
    # o: the scratch from here on serves each of the calls below in turn
    pinv_into(Ap, A, ws, o)
    if g[G_KIND] == TEACH_SENSOR:  # distal teaching, with A, b before this step's update
        _sensor_target_to_motor(g, Ap, b, m, ws, o)
    pinv_into(Lp, L, ws, o)
    _mv(v, Lp, xi)  # postdiction error
    _mv(chi, Lp.T, v)
    _mu_and_epsrel(mu, epsrel, v, chi, A, C, gp, p[P_SENSE])
    v2 = 0.0
    xi2 = 0.0
    for i in range(n):  # v_avg += 0.1 (v - v_avg); |v|^2, |xi|^2
        v_avg[i] += 0.1 * (v[i] - v_avg[i])
        v2 += v[i] * v[i]
        xi2 += xi[i] * xi[i]
    ee = 0.1 / (v2 + 0.001) if p[P_LOGARITHMIC] != 0.0 else 1.0
    rho = 1.0  # reward factor: clip(1 - gamma tanh(r), 0.01, 2)
    if reward == reward:  # (NaN: no reward this step)
        rho = min(max(1.0 - gamma * np.tanh(reward), 0.01), 2.0)
    info[I_PREDICTION] = xi2
    info[I_POSTDICTION] = v2
    info[I_LEARNED] = 1.0

    if eps_a > 0.0:
        _model_update(A, b, S, xi, x, y, _mv(eta, Ap, xi), eps_a, p[P_DAMPING],
                      p[P_CAUSEAWARE], p[P_EXTENDED] != 0.0)
    if eps_c > 0.0:
        _controller_update(C, h, mu, v, x, y, epsrel, ee * eps_c * rho, p[P_HARMONY],
                           p[P_DAMPING])
        if g[G_KIND] == TEACH_MOTOR and gamma > 0.0:
            info[I_TEACHING] = _teaching_update(C, h, Lp, A, g[G_TARGET:G_TARGET + m],
                                                y_old, gp, x, gamma, eps_c, ws, o)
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
    return (step.compile((_VEC,) * 8 + (numba.intp, numba.float64, numba.boolean)),
            set_motor_target.compile((_VEC, _VEC)),
            set_sensor_target.compile((_VEC, _VEC)))
