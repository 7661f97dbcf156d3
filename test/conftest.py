"""Shared fixtures. For the tests over real DDS: an isolated ROS domain, a client node, logs."""

from __future__ import annotations

import logging
import os
import random
from collections.abc import Iterator
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "slow: takes tens of seconds (still part of the suite)")
    config.addinivalue_line("markers", "ros: runs nodes over real DDS (scripts/test.sh runs these"
                            " one at a time, after the others in parallel)")
    config.addinivalue_line("markers", "load_tolerant: over DDS, but nothing it asserts depends"
                            " on the machine's load (a benchmark's smoke run): not `ros`, so it"
                            " runs beside the offline tests")
    # every skip and expected failure listed with its reason in the short summary, never silent
    config.option.reportchars = "".join(
        dict.fromkeys((config.option.reportchars or "").replace("N", "") + "sxX"))


class Resent(logging.Handler):
    """The requests RosClient.call sent again (its module's WARNINGs)."""

    def __init__(self) -> None:
        super().__init__(logging.WARNING)
        self.messages: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        self.messages.append(record.getMessage())


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """``ros`` on every test over DDS (it takes the ``ros_env`` fixture, directly or not) but the
    ``load_tolerant`` ones: their timing must not share the CPUs with other tests."""
    for item in items:
        if ("ros_env" in getattr(item, "fixturenames", ())
                and item.get_closest_marker("load_tolerant") is None):
            item.add_marker(pytest.mark.ros)


@pytest.fixture(autouse=True)
def nothing_sent_again() -> Iterator[None]:
    """A test errs whose service requests needed sending again (RosClient.call's second
    attempt, logged by piezo_control.ros.client): a retry that hid a lost answer hid a bug."""
    logger, resent = logging.getLogger("piezo_control.ros.client"), Resent()
    logger.addHandler(resent)
    try:
        yield
    finally:
        logger.removeHandler(resent)
    assert resent.messages == [], "service requests sent again"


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


