"""`python -m gso_msgs_py.dds`: the loopback policy as shell `export` lines (what
use_loopback_profile() would change in this environment), for ros_ws/activate: one policy,
written once, in Python."""

import os
import shlex

from . import use_loopback_profile

env = dict(os.environ)
use_loopback_profile(env)
for key, value in env.items():
    if os.environ.get(key) != value:
        print(f"export {key}={shlex.quote(value)}")
