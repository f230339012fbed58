"""The robots' own control code, engine-neutral (no ROS, no engine): what LpzRobots
computes in C++ around ODE, computed once here for both engines (compiled with numba).

- SPHERICAL's slider servo (OneAxisServo::set with PID::step): every physics step of
  LpzRobots (10 ms), F = KP (e + I + D), e = target - position, I += dt e KI clipped to
  +-0.5, D = KD de/dt clipped to +-0.9, F clipped to +-KP; the first call gives 0. The
  position is LpzRobots' slider position, the shell's offset from the mass along the
  axis, so the mass goes to -target; F pushes the shell along +axis and the mass along
  -axis.
- SPHERICAL's spin damping (Sphererobot3Masses::doInternalStuff): a torque
  -0.05 roughness w_z about the vertical while |w_z| > 0.2 rad/s.
"""

from __future__ import annotations

import numba

# servo table columns: the range (min, max of the target, m), the PID's KP, KI, KD, the
# speed cap of both parts (m/s); state: the last time, the last error, the integral
S_MIN, S_MAX, S_KP, S_KI, S_KD, S_VMAX = range(6)
ST_LAST, ST_ERROR, ST_I = range(3)
SERVO_PARAMS = 6
SERVO_STATE = 3
KI, KD, MAX_VELOCITY = 0.5, 0.1, 10.0  # SliderServo(..., damp 0.1, integration 0.5), maxVel
STOP_FACTOR = 1.3  # joint stops at 1.3 x the servo range (OneAxisServo's jointLimit)
SPIN_THRESHOLD = 0.2  # rad/s
SPIN_DAMPING = 0.05  # x the robot surface's roughness, N m s
LPZ_STEP = 0.01  # s: LpzRobots' physics step, at which it runs this code


def ticks(control_period: float, substeps: int) -> int:
    """How often per control period the servo runs: at LpzRobots' 10 ms (once per control
    period of 10 ms or less), or at every physics substep where these do not divide."""
    n = max(1, round(control_period / LPZ_STEP))
    return n if substeps % n == 0 else substeps


def servo_params(reach: float, kp: float) -> tuple[float, ...]:
    """One slider servo's table row: target range +-reach (m), gain kp (N/m)."""
    return (-reach, reach, kp, KI, KD, MAX_VELOCITY)


def reset_state(state) -> None:
    """Servo state before the first call (numpy array (k, SERVO_STATE))."""
    state[:, ST_LAST] = -1.0
    state[:, ST_ERROR] = 0.0
    state[:, ST_I] = 0.0


@numba.njit(cache=True)
def pid_force(p, s, command, position, t):
    """The force of one slider servo at time t (s) for a command in [-1, 1] and the
    slider position (m); p: its table row, s: its state row (updated)."""
    target = min(max(command, -1.0), 1.0)
    target = target * p[S_MAX] if target > 0 else -target * p[S_MIN]
    force = 0.0
    last = s[ST_LAST]
    if last != -1.0 and t - last > 0.0:
        dt = t - last
        error = target - position
        derivative = (s[ST_ERROR] - error) / dt
        integral = min(0.5, max(-0.5, s[ST_I] + dt * error * p[S_KI]))
        d_term = min(0.9, max(-0.9, -derivative * p[S_KD]))
        force = p[S_KP] * (error + integral + d_term)
        s[ST_ERROR] = error
        s[ST_I] = integral
    s[ST_LAST] = t
    return min(p[S_KP], max(-p[S_KP], force))


@numba.njit(cache=True)
def spin_torque(coefficient, w_z):
    """The spin damping torque about the vertical, N m (0 below the threshold)."""
    if coefficient > 0.0 and abs(w_z) > SPIN_THRESHOLD:
        return -coefficient * w_z
    return 0.0
