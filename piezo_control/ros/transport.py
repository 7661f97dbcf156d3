"""Fast DDS between the nodes over UDP, never shared memory (see use_own_transport)."""


from __future__ import annotations

import os
from pathlib import Path

LOCAL_UDP_PROFILE = Path(__file__).with_name("fastdds_localhost_udp.xml")
HOSTS_PROFILE = Path(__file__).with_name("fastdds_hosts.xml")  # reliable streams across hosts


def use_own_transport() -> None:
    """Fast DDS between processes over UDP, not shared memory, unless the environment already
    configures Fast DDS (FASTRTPS_DEFAULT_PROFILES_FILE, FASTDDS_BUILTIN_TRANSPORTS). Call
    before rclpy.init.

    Each shared-memory port holds a lock that every writer to it takes, from any process, and a
    process that opens a port runs a health check that sleeps a third of the port's
    healthy_check_timeout_ms (set by its creator) while the port's listener looks idle: a tool
    joining the graph could stop the loop for that long. Over UDP no other process holds
    anything the loop waits on, at the same latency (docs/safety.md).

    With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST rmw_fastrtps adds the shared-memory transport
    itself, so FASTDDS_BUILTIN_TRANSPORTS has no effect there: the node takes LOCAL_UDP_PROFILE
    (the same localhost discovery, over UDP) and leaves the range to the profile. With static
    peers rmw's own localhost set-up stays (it is what reaches them). Another rmw is left as
    it is: the profile's SYSTEM_DEFAULT range would be its own default, the subnet.

    Beyond localhost (SUBNET, static peers) the node also takes HOSTS_PROFILE: its reliable
    writers and readers repair a lost sample within milliseconds, not on Fast DDS's 3 s
    heartbeat (docs/hosts.md)."""
    if ("FASTRTPS_DEFAULT_PROFILES_FILE" in os.environ or "FASTDDS_BUILTIN_TRANSPORTS" in os.environ
            or not os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps").startswith("rmw_fastrtps")):
        return
    localhost = (os.environ.get("ROS_LOCALHOST_ONLY") == "1"
                 or os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST")
    if not localhost or os.environ.get("ROS_STATIC_PEERS"):
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(HOSTS_PROFILE)
    if not localhost:
        os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    elif not os.environ.get("ROS_STATIC_PEERS"):
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOCAL_UDP_PROFILE)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
        os.environ.pop("ROS_LOCALHOST_ONLY", None)
