"""DDS stays on loopback: whatever the user set after `source ros_ws/activate`, a node's
sockets are bound to 127.0.0.1 only (never 0.0.0.0 or the host's address)."""
from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import REPO
from rosproc import fresh_domain


def udp_addresses(pid: int) -> set[str]:
    """Local IPv4 addresses of the UDP sockets process `pid` holds."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    found = set()
    for line in Path("/proc/net/udp").read_text().splitlines()[1:]:
        parts = line.split()
        if parts[9] in inodes:
            hex_ip = parts[1].split(":")[0]
            found.add(socket.inet_ntoa(bytes.fromhex(hex_ip)[::-1]))
    return found


@pytest.mark.parametrize("range_", ["LOCALHOST", "SUBNET", ""])
def test_a_node_listens_on_loopback_only_whatever_discovery_range_is_exported(tmp_path,
                                                                              range_):
    env = dict(os.environ, ROS_DOMAIN_ID=str(fresh_domain()), PYTHONUNBUFFERED="1")
    # as a user's shell has it: the profile from activate (the source tree's path), then
    # a discovery range exported by hand
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(REPO / "gso_msgs_py" / "gso_msgs_py" / "dds"
                                                / "loopback.xml")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = range_
    env.pop("GSO_DDS_NETWORK", None)
    proc = subprocess.Popen(["ros2", "run", "gso_controller", "homeokinetic", "--ros-args", "-p",
                             "n_sensors:=2"], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline, addresses = time.monotonic() + 30, set()
        while time.monotonic() < deadline and not addresses:
            time.sleep(0.5)
            addresses = udp_addresses(proc.pid)
        time.sleep(1.0)
        addresses = udp_addresses(proc.pid)
        assert addresses, "the node opened no UDP socket"
        assert addresses == {"127.0.0.1"}, addresses
    finally:
        proc.terminate()
        proc.wait(15)


def test_activate_and_the_nodes_share_one_policy():
    """ros_ws/activate applies the policy of gso_msgs_py.dds (no second copy in bash)."""
    out = subprocess.run(["bash", "-c", f"source {REPO}/ros_ws/activate && "
                          "echo $ROS_AUTOMATIC_DISCOVERY_RANGE $RMW_FASTRTPS_USE_QOS_FROM_XML"],
                         env={k: v for k, v in os.environ.items()
                              if k not in ("FASTRTPS_DEFAULT_PROFILES_FILE",
                                           "ROS_AUTOMATIC_DISCOVERY_RANGE")},
                         capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["SYSTEM_DEFAULT", "1"], out
    assert "loopback.xml" not in (REPO / "ros_ws" / "activate").read_text()
    assert sys.executable


def test_another_checkouts_profile_is_replaced_by_ours_and_a_users_own_is_kept(tmp_path):
    """(A shell that had sourced one checkout's activate ran another checkout's tests: the
    first one's loopback.xml counted as the user's own profile, so a command with
    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST kept LOCALHOST and found no daemon.)"""
    from gso_msgs_py.dds import LOOPBACK_PROFILE, use_loopback_profile
    other = tmp_path / "other_checkout_loopback.xml"
    other.write_text(LOOPBACK_PROFILE.read_text())
    env = {"FASTRTPS_DEFAULT_PROFILES_FILE": str(other),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert use_loopback_profile(env) == str(LOOPBACK_PROFILE)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(LOOPBACK_PROFILE)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    mine = tmp_path / "mine.xml"
    mine.write_text("<profiles/>")
    env = {"FASTRTPS_DEFAULT_PROFILES_FILE": str(mine),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert use_loopback_profile(env) == str(mine)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_the_loopback_profile_is_well_formed_xml():
    """(Fast DDS's parser forgave a `--` inside a comment; a strict parser, or another
    DDS tool reading the file, does not.)"""
    import xml.etree.ElementTree as ET
    root = ET.parse(REPO / "gso_msgs_py" / "gso_msgs_py" / "dds" / "loopback.xml").getroot()
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    assert root.find("f:participant", ns).get("profile_name") == "gso_loopback"
    beat = root.find("f:data_writer/f:times/f:heartbeatPeriod/f:nanosec", ns)
    assert beat is not None and int(beat.text) == 100_000_000
