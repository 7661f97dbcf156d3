"""Shared fixtures. For the tests over real DDS: an isolated ROS domain, a client node, logs."""

from __future__ import annotations

import os
import random
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: takes tens of seconds (still part of the suite)")
    # every skip and expected failure listed with its reason in the short summary, never silent
    config.option.reportchars = "".join(
        dict.fromkeys((config.option.reportchars or "").replace("N", "") + "sxX"))


@pytest.fixture(autouse=True)
def nothing_sent_again() -> Iterator[None]:
    """A test errs whose service requests needed sending again (RosClient.call's second
    attempt, piezo_control.ros.client.RESENT): a retry that hid a lost answer hid a bug."""
    def resent() -> list[str]:
        client = sys.modules.get("piezo_control.ros.client")
        return client.RESENT if client is not None else []

    before = len(resent())
    yield
    assert resent()[before:] == [], "service requests sent again"


@pytest.fixture(scope="session")
def ros_env() -> dict[str, str]:
    """A random domain on localhost only, for this process and every node it starts, with
    Fast DDS as the package sets it up.

    Set before the first rclpy.init() of the session, which reads it; concurrent test runs on the
    same machine then do not see each other's nodes.
    """
    os.environ["ROS_DOMAIN_ID"] = str(random.randint(100, 200))
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    # The nodes' own Fast DDS set-up (transport.use_own_transport), whatever the shell has.
    for name in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_BUILTIN_TRANSPORTS",
                 "ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY"):
        os.environ.pop(name, None)
    # Children import piezo_control from this tree whether or not it is installed.
    os.environ["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p)
    return dict(os.environ)


@pytest.fixture(scope="session")
def ros_client(ros_env: dict[str, str]) -> Iterator[object]:
    import rclpy

    from piezo_control.ros.client import RosClient

    client = RosClient("piezo_test_client")
    yield client
    client.close()
    rclpy.try_shutdown()


@pytest.fixture
def topic_log(ros_client: object) -> Iterator[object]:
    """``topic_log(topic)`` makes a TopicLog; subscriptions are removed at teardown."""
    from ros_helpers import TopicLog

    logs: list[TopicLog] = []

    def make(topic: str) -> TopicLog:
        logs.append(TopicLog(ros_client, topic))
        return logs[-1]

    yield make
    for log in logs:
        ros_client.node.destroy_subscription(log.subscription)


