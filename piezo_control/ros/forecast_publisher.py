"""The publisher of ``voltage_command_forecast`` (trajectory_msgs/JointTrajectory, eq. (P1)):
a forecast packed by the CDR codec (:class:`~piezo_control.bags.cdr.CommandForecastWriter`, one
writer a length), published only while someone subscribes (the plant does). The excitation node
publishes its program's next commands with it; the layout is the controller's. A forecast of
several joints names them all, each point holding a command a joint."""

from __future__ import annotations

from collections.abc import Sequence

from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory

from piezo_control.bags import cdr
from piezo_control.params.interface import INPUT_DEPTH, VOLTAGE_COMMAND_FORECAST
from piezo_control.ros.intra_process import Hub

# (each predicted command's time after the sample [ns], the commands [V]), as the runtimes give
Forecast = tuple[list[int], list[float]]


class ForecastPublisher:
    """``voltage_command_forecast`` of its joints (the module's docstring).

    Parameters
    ----------
    node : Node
        The publishing node.
    hub : Hub
        Its hub (in-process handover, or DDS).
    joints : sequence of str
        The joint (or joints), as ``joint_names``.
    """

    def __init__(self, node: Node, hub: Hub, joints: Sequence[str]) -> None:
        self.publisher = hub.create_publisher(node, JointTrajectory, VOLTAGE_COMMAND_FORECAST,
                                              INPUT_DEPTH)
        self.joints = list(joints)
        self.writers: dict[int, cdr.CommandForecastWriter] = {}  # by length

    def publish(self, stamp_ns: int, forecast: Forecast | None) -> None:
        """The forecast following the command of the sample stamped ``stamp_ns`` [ns]; None
        (none due) or nobody subscribing: nothing.

        Parameters
        ----------
        stamp_ns : int
            The stamp of the sample whose command the forecast follows [ns] (``header.stamp``).
        forecast : Forecast or None
            The offsets [ns] and the commands [V] (of several joints: point-major).
        """
        # the runtime first (it says no for most samples), cheaper than asking rcl
        if forecast is None or self.publisher.get_subscription_count() == 0:
            return
        offsets, commands = forecast
        writer = self.writers.get(len(offsets))
        if writer is None:
            writer = self.writers[len(offsets)] = cdr.CommandForecastWriter(self.joints,
                                                                            len(offsets))
        self.publisher.publish_values((stamp_ns, self.joints, offsets, commands), writer.pack,
                                      stamp_ns, offsets, commands)
