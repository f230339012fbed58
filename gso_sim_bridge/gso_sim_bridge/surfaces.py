"""LpzRobots' surfaces (ode_robots/osg/substance.cpp) and their pairing rule, for both
engines (no ROS, no engine).

A substance has a roughness r, a force-dependent slip s (m/(s N)), a hardness h and an
elasticity e. Two touching substances make a contact with
    mu = r1 r2,   slip = s1 + s2  (force-dependent slip only from 1e-4 on),
    a spring kp = 100 h1 h2 / (h1 + h2),
    a damper kd = 50 ((1 - e1) h2 + (1 - e2) h1) / (h1 + h2),
which ODE is given, for a physics step h, as ERP = h kp / (h kp + kd), CFM = 1 / (h kp + kd).
The friction is ODE's: in each of two tangent directions the force F opposes the sliding
speed v as v = slip F, bounded by mu N (N the normal force): ODE's dContactApprox1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

# ODE's contact mode bits (ode/contact.h)
CONTACT_SOFT_ERP, CONTACT_SOFT_CFM = 0x008, 0x010
CONTACT_SLIP1, CONTACT_SLIP2 = 0x100, 0x200
CONTACT_APPROX1 = 0x7000


@dataclass(frozen=True)
class Substance:
    roughness: float
    slip: float
    hardness: float
    elasticity: float


def plastic(roughness: float = 0.8) -> Substance:
    return Substance(roughness, 0.01, 40.0, 0.5)


def rubber(hardness: float) -> Substance:
    return Substance(3.0, 0.0, hardness, 0.95)


def foam(hardness: float) -> Substance:
    return Substance(2.0, 0.1, hardness, 0.0)


# LpzRobots' default surface: its ground plane and every obstacle
FLOOR = plastic(0.8)
# the robots' surfaces by name (RobotConfig.substance): the default, and the foam of the
# 2007 reward simulation (simulations/reinforcement: toFoam(10))
ROBOT_SURFACES = {"plastic": plastic(0.8), "foam": foam(10.0)}


def friction(s1: Substance, s2: Substance) -> tuple[float, float]:
    """(mu, slip) of a contact between two substances."""
    return s1.roughness * s2.roughness, s1.slip + s2.slip


def ode_contact(s1: Substance, s2: Substance, step_size: float) -> np.ndarray:
    """(mode, mu, soft ERP, soft CFM, slip) of an ODE contact between two substances."""
    h1, h2 = s1.hardness, s2.hardness
    kp = 100.0 * h1 * h2 / (h1 + h2)
    kd = 50.0 * ((1.0 - s1.elasticity) * h2 + (1.0 - s2.elasticity) * h1) / (h1 + h2)
    mu, slip = friction(s1, s2)
    mode = CONTACT_SOFT_ERP | CONTACT_SOFT_CFM | CONTACT_APPROX1
    if slip >= 1e-4:
        mode |= CONTACT_SLIP1 | CONTACT_SLIP2
    return np.array([mode, mu, step_size * kp / (step_size * kp + kd),
                     1.0 / (step_size * kp + kd), slip])


@numba.njit(cache=True)
def tangents(n, t1, t2):
    """Two unit tangents of the unit normal n (into t1, t2): as ODE picks its friction
    directions (a tangent in the plane of n's two largest components, then n x t1)."""
    if abs(n[2]) > math.sqrt(0.5):
        a = math.sqrt(n[1] * n[1] + n[2] * n[2])
        t1[0], t1[1], t1[2] = 0.0, -n[2] / a, n[1] / a
    else:
        a = math.sqrt(n[0] * n[0] + n[1] * n[1])
        t1[0], t1[1], t1[2] = -n[1] / a, n[0] / a, 0.0
    t2[0] = n[1] * t1[2] - n[2] * t1[1]
    t2[1] = n[2] * t1[0] - n[0] * t1[2]
    t2[2] = n[0] * t1[1] - n[1] * t1[0]


@numba.njit(cache=True)
def friction_force(v, n, normal_force, mu, slip, out, t1, t2):
    """ODE's friction (dContactApprox1 with force-dependent slip) on a body whose contact
    point slides at v (world) on a surface of unit normal n: in each tangent direction
    -v.t / slip, bounded by mu N (no slip: the bound against the sliding direction)."""
    tangents(n, t1, t2)
    bound = mu * max(normal_force, 0.0)
    for k in range(3):
        out[k] = 0.0
    for t in (t1, t2):
        vt = v[0] * t[0] + v[1] * t[1] + v[2] * t[2]
        if slip > 0.0:
            f = min(max(-vt / slip, -bound), bound)
        else:
            f = -bound if vt > 0 else (bound if vt < 0 else 0.0)
        for k in range(3):
            out[k] += f * t[k]
