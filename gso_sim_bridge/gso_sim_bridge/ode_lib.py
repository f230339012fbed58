"""A small ctypes binding of libode (ODE 0.16, double precision): the functions the
ODE robots need, and nothing else (no ROS import).

Why our own binding: Debian's python3-pyode is built for the system Python (our venv
is another one), its contact-mode constants are those of an older ODE and its
setSphereTotal takes the mass for a density; PyPI's ctypes bindings call ODE from
Python, one ctypes call (~1 us) per function, and a physics step makes dozens. Here the
set-up calls go through ctypes, and the per-step calls are made from numba-compiled code
(`ode_robots.py`) through `c_function`: a call of a C function at an address, as C makes
it (nanoseconds). The addresses are an argument of the compiled code (`step_addresses`),
so that it can be cached on disk (a libode address differs from process to process).

    lib = ode_lib.load()        # OdeUnavailable (one line naming the apt package) if missing
    w = lib.dWorldCreate()
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
from types import SimpleNamespace

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .errors import OdeUnavailable  # (raised here; callers import it from .errors)

INSTALL = "sudo apt-get install libode8"

P = ctypes.c_void_p  # every ODE id (world, body, geom, joint, group) and every array
D = ctypes.c_double
I = ctypes.c_int  # noqa: E741
PD = ctypes.POINTER(ctypes.c_double)

# name: (result, argument types). Arrays (dMass, dMatrix3, dContact buffers) are passed
# as addresses (c_void_p) of numpy arrays the caller owns.
FUNCTIONS = {
    "dInitODE2": (I, (ctypes.c_uint,)),
    "dGetConfiguration": (ctypes.c_char_p, ()),
    "dWorldCreate": (P, ()),
    "dWorldDestroy": (None, (P,)),
    "dWorldSetGravity": (None, (P, D, D, D)),
    "dWorldSetERP": (None, (P, D)),
    "dWorldSetCFM": (None, (P, D)),
    "dWorldSetContactMaxCorrectingVel": (None, (P, D)),
    "dWorldSetContactSurfaceLayer": (None, (P, D)),
    "dWorldStep": (I, (P, D)),
    "dJointGroupCreate": (P, (I,)),
    "dJointGroupDestroy": (None, (P,)),
    "dJointGroupEmpty": (None, (P,)),
    "dBodyCreate": (P, (P,)),
    "dBodySetPosition": (None, (P, D, D, D)),
    "dBodySetRotation": (None, (P, P)),
    "dBodySetMass": (None, (P, P)),
    "dBodyGetPosition": (PD, (P,)),
    "dBodyGetQuaternion": (PD, (P,)),
    "dBodyGetRotation": (PD, (P,)),
    "dBodyGetLinearVel": (PD, (P,)),
    "dBodyGetAngularVel": (PD, (P,)),
    "dBodySetLinearVel": (None, (P, D, D, D)),
    "dBodyAddTorque": (None, (P, D, D, D)),
    "dMassSetSphere": (None, (P, D, D)),
    "dMassSetCapsule": (None, (P, D, I, D, D)),
    "dMassAdjust": (None, (P, D)),
    "dCreateSphere": (P, (P, D)),
    "dCreateCapsule": (P, (P, D, D)),
    "dCreateBox": (P, (P, D, D, D)),
    "dCreatePlane": (P, (P, D, D, D, D)),
    "dGeomDestroy": (None, (P,)),
    "dGeomSetBody": (None, (P, P)),
    "dGeomGetBody": (P, (P,)),
    "dGeomSetPosition": (None, (P, D, D, D)),
    "dGeomSetRotation": (None, (P, P)),
    "dGeomSetOffsetRotation": (None, (P, P)),
    "dGeomGetPosition": (PD, (P,)),
    "dGeomGetRotation": (PD, (P,)),
    "dCollide": (I, (P, P, I, P, I)),
    "dJointCreateContact": (P, (P, P, P)),
    "dJointCreateSlider": (P, (P, P)),
    "dJointCreateHinge2": (P, (P, P)),
    "dJointAttach": (None, (P, P, P)),
    "dJointSetFeedback": (None, (P, P)),
    "dJointSetSliderAxis": (None, (P, D, D, D)),
    "dJointSetSliderParam": (None, (P, I, D)),
    "dJointGetSliderPosition": (D, (P,)),
    "dJointAddSliderForce": (None, (P, D)),
    "dJointSetHinge2Anchor": (None, (P, D, D, D)),
    "dJointSetHinge2Axes": (None, (P, P, P)),
    "dJointSetHinge2Param": (None, (P, I, D)),
    "dJointGetHinge2Angle2Rate": (D, (P,)),
}

# joint parameters (ode/common.h): the first axis' group, + PARAM_GROUP for the second
PARAM_LO_STOP, PARAM_HI_STOP, PARAM_VEL, PARAM_FMAX = 0, 1, 2, 5
PARAM_CFM, PARAM_STOP_ERP, PARAM_STOP_CFM = 8, 9, 10
PARAM_GROUP = 0x100

# struct sizes in doubles (double precision, x86-64): dMass (mass, c[4], I[12]);
# dContact = dSurfaceParameters (int mode + padding, 14 dReal) + dContactGeom (pos[4],
# normal[4], depth, g1, g2, side1 + side2) + fdir1[4]; dJointFeedback (4 x dVector3)
MASS_SIZE = 17
CONTACT_SIZE = 31
CONTACT_BYTES = 8 * CONTACT_SIZE
# offsets (in doubles) inside one dContact
C_MODE, C_MU, C_SOFT_ERP, C_SOFT_CFM, C_SLIP1, C_SLIP2, C_GEOM = 0, 1, 8, 9, 13, 14, 15
FEEDBACK_SIZE = 16


@functools.cache
def load() -> SimpleNamespace:
    """libode with the FUNCTIONS declared, initialised once per process (GSO_LIBODE: a
    library path to use instead of the system's)."""
    name = os.environ.get("GSO_LIBODE") or ctypes.util.find_library("ode") or "libode.so.8"
    try:
        cdll = ctypes.CDLL(name)
    except OSError:
        raise OdeUnavailable(f"physics 'ode' needs libode (ODE 0.16), which is not installed "
                             f"here: {INSTALL}") from None
    lib = SimpleNamespace(path=name)
    for fname, (res, args) in FUNCTIONS.items():
        try:
            fn = getattr(cdll, fname)
        except AttributeError:
            raise OdeUnavailable(f"{name} has no {fname}: physics 'ode' needs ODE 0.16 "
                                 f"({INSTALL})") from None
        fn.restype, fn.argtypes = res, list(args)
        setattr(lib, fname, fn)
    config = lib.dGetConfiguration().decode()
    if "ODE_double_precision" not in config.split():
        raise OdeUnavailable(f"{name} is a single-precision build ({config}); physics 'ode' "
                             f"needs the double-precision one ({INSTALL})")
    lib.dInitODE2(0)
    lib.config = config
    return lib


def available() -> bool:
    try:
        load()
    except OdeUnavailable:
        return False
    return True


# --- calls from compiled code -------------------------------------------------------------


def c_function(restype, *argtypes):
    """A numba intrinsic `call(address, (arg, ...))` of the C function at `address` with
    the signature restype(*argtypes) (numba types). ODE ids and addresses are int64 (on
    x86-64 and aarch64 a pointer argument is passed as a 64-bit integer)."""
    @intrinsic
    def call(typingctx, address, args):
        def codegen(context, builder, signature, llargs):
            fnty = ir.FunctionType(context.get_value_type(restype),
                                   [context.get_value_type(t) for t in argtypes])
            fn = builder.inttoptr(llargs[0], fnty.as_pointer())
            values = cgutils.unpack_tuple(builder, llargs[1], len(argtypes))
            return builder.call(fn, [context.cast(builder, v, have, want) for v, have, want
                                     in zip(values, args.types, argtypes, strict=True)])
        return restype(address, args), codegen
    return call


_ID, _I32, _F64 = types.int64, types.int32, types.float64
_VEC = types.CPointer(types.float64)
_NONE = types.none
# the functions the compiled step calls, in the order of step_addresses()
STEP = {
    "dCollide": c_function(_I32, _ID, _ID, _I32, _ID, _I32),
    "dJointCreateContact": c_function(_ID, _ID, _ID, _ID),
    "dJointAttach": c_function(_NONE, _ID, _ID, _ID),
    "dGeomGetBody": c_function(_ID, _ID),
    "dWorldStep": c_function(_I32, _ID, _F64),
    "dJointGroupEmpty": c_function(_NONE, _ID),
    "dJointGetSliderPosition": c_function(_F64, _ID),
    "dJointAddSliderForce": c_function(_NONE, _ID, _F64),
    "dBodyGetLinearVel": c_function(_VEC, _ID),
    "dBodySetLinearVel": c_function(_NONE, _ID, _F64, _F64, _F64),
    "dBodyGetAngularVel": c_function(_VEC, _ID),
    "dBodyAddTorque": c_function(_NONE, _ID, _F64, _F64, _F64),
    "dJointSetHinge2Param": c_function(_NONE, _ID, _I32, _F64),
    "dJointGetHinge2Angle2Rate": c_function(_F64, _ID),
    "dJointSetFeedback": c_function(_NONE, _ID, _ID),
    "dBodyGetPosition": c_function(_VEC, _ID),
    "dBodyGetQuaternion": c_function(_VEC, _ID),
    "dBodyGetRotation": c_function(_VEC, _ID),
}


def step_addresses() -> np.ndarray:
    """The addresses of the STEP functions in this process, in STEP's order (int64)."""
    lib = load()
    return np.array([ctypes.cast(getattr(lib, name), ctypes.c_void_p).value for name in STEP],
                    dtype=np.int64)
