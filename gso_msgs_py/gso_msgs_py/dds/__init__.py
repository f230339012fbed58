"""The DDS network policy of the stack: loopback only unless asked otherwise.

`use_loopback_profile()` is called by every entry point (nodes, the ros2
fallback, the demo, the tests) before the first DDS participant of the process:
it points Fast DDS at `loopback.xml` (UDP bound to 127.0.0.1, shared memory,
discovery to 127.0.0.1, no multicast) unless the user chose a profile of their
own (FASTRTPS_DEFAULT_PROFILES_FILE / FASTDDS_DEFAULT_PROFILES_FILE) or opted into
the real network with GSO_DDS_NETWORK=1.

With our profile the discovery range is set to SYSTEM_DEFAULT, which makes rmw
take the profile as it is: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST would add a UDP
transport of rmw's own bound to every interface (rmw_fastrtps_shared_cpp,
participant.cpp), the sockets on eth0 this profile exists to avoid.
"""

from __future__ import annotations

import os
from pathlib import Path

LOOPBACK_PROFILE = Path(__file__).with_name("loopback.xml")
PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


MARK = 'profile_name="gso_loopback"'  # (in loopback.xml)


def is_loopback_profile(path: str) -> bool:
    """Is `path` our profile, however it is named (the source tree's, the colcon build's
    symlink to it, a relative path), or another checkout's (a shell that sourced one
    checkout's ros_ws/activate and runs another's: that one's profile is put in)?"""
    try:
        if Path(path).resolve() == LOOPBACK_PROFILE.resolve():
            return True
        with open(path, encoding="utf-8", errors="replace") as f:
            return MARK in f.read(1 << 16)
    except OSError:
        return False


def use_loopback_profile(env: dict | None = None) -> str | None:
    """Put the loopback policy into `env` (default: os.environ) unless the user chose
    otherwise; returns the profile in force (None: Fast DDS's own defaults)."""
    env = os.environ if env is None else env
    chosen = next((env[v] for v in PROFILE_VARS if env.get(v)), None)
    if chosen and not is_loopback_profile(chosen):
        return chosen  # the user's own profile
    if not chosen and env.get("GSO_DDS_NETWORK", "") not in ("", "0"):
        return None  # opted into the real network
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOOPBACK_PROFILE)  # Fast DDS 2.x (Jazzy)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    env["RMW_FASTRTPS_USE_QOS_FROM_XML"] = "1"  # the profile's memory policy (see the XML)
    return str(LOOPBACK_PROFILE)
