"""transport.use_own_transport: the Fast DDS set-up a node takes from its environment (that the
nodes then map no shared-memory port, for real: test_ros_loop)."""

from __future__ import annotations

import os

import pytest

from piezo_control.ros import transport

KEYS = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOCALHOST_ONLY", "ROS_STATIC_PEERS",
        "FASTDDS_BUILTIN_TRANSPORTS", "FASTRTPS_DEFAULT_PROFILES_FILE", "RMW_IMPLEMENTATION")
PROFILE = str(transport.LOCAL_UDP_PROFILE)
UDP = {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4"}
HOSTS = {"FASTRTPS_DEFAULT_PROFILES_FILE": str(transport.HOSTS_PROFILE)}  # beyond localhost
LOCAL_UDP = {"FASTRTPS_DEFAULT_PROFILES_FILE": PROFILE,
             "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT"}

CASES = {
    "nothing set (the subnet)": ({}, {**UDP, **HOSTS}),
    "subnet": ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
               {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", **UDP, **HOSTS}),
    "subnet with static peers": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_STATIC_PEERS": "10.0.0.2"},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET", "ROS_STATIC_PEERS": "10.0.0.2", **UDP,
         **HOSTS}),
    "localhost": ({"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}, LOCAL_UDP),
    "deprecated localhost only": ({"ROS_LOCALHOST_ONLY": "1"}, LOCAL_UDP),
    "localhost with static peers": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "10.0.0.2"},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "10.0.0.2", **HOSTS}),
    "localhost, Fast DDS named": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"},
        {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp", **LOCAL_UDP}),
    "localhost, another rmw": (  # its SYSTEM_DEFAULT would be the subnet
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}),
    "the user's transports": ({"FASTDDS_BUILTIN_TRANSPORTS": "SHM"},
                              {"FASTDDS_BUILTIN_TRANSPORTS": "SHM"}),
    "the user's profile": (
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTRTPS_DEFAULT_PROFILES_FILE": "my.xml"},
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTRTPS_DEFAULT_PROFILES_FILE": "my.xml"}),
}


@pytest.mark.parametrize("given, expected", CASES.values(), ids=CASES.keys())
def test_transport_follows_the_environment(monkeypatch: pytest.MonkeyPatch, given: dict,
                                           expected: dict) -> None:
    for key in KEYS:
        monkeypatch.setenv(key, "")  # so that the test's end puts back what was there before
        monkeypatch.delenv(key)
    for key, value in given.items():
        monkeypatch.setenv(key, value)
    transport.use_own_transport()
    assert {key: os.environ[key] for key in KEYS if key in os.environ} == expected

