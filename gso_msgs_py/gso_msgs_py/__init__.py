"""The interface contract of the GSO node stack (see `contract.py`: topic names, QoS,
message <-> numpy conversion, stamp rules), used as `import gso_msgs_py as contract`.

The contract is loaded on first use (PEP 562), so that the ROS-free module
`gso_msgs_py.spec` (parameter specs, shared by the ROS-free cores and the nodes) can be
imported without rclpy.
"""

import importlib


def __getattr__(name: str):
    if name.startswith("__"):
        raise AttributeError(name)
    contract = importlib.import_module(__name__ + ".contract")
    return contract if name == "contract" else getattr(contract, name)
