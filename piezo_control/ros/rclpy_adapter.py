"""What the package needs of rclpy beyond its public API, all of it here (rclpy 7.1, Jazzy).

Below, for each, why the public API does not do. ``test/test_ros_rclpy_adapter.py`` checks each
against the installed rclpy and fails naming what changed; at run time a missing attribute is a
RuntimeError naming it, at node start, never a failure in the loop.

- :func:`launch_values`: a node's launch values before its parameters are declared. rclpy keeps
  them in ``Node._parameter_overrides`` and has no getter; the only public way to them is to
  declare, and a bad value then fails inside rclpy with an exception that carries no value, only
  text, where the node must say in one line which value is bad and what the parameter takes.
- :func:`request_taker`: a service's pending request taken without an executor, as rclpy's own
  executors take it (``Service.handle.service_take_request``). The public way, an executor of
  their own for the parameter services, costs eight times as much per look or more, and cannot
  look at the set services alone: the fastest empty ``spin_once(0)`` of an EventsExecutor took
  40-80 us, a SingleThreadedExecutor's more, against 5 us for a take at each of the six
  services (AMD EPYC, nproc 2; ``pytest -s test/test_ros_rclpy_adapter.py -k cost`` prints
  both figures).
- :class:`HostedParameterServices`: rclpy's ParameterService of a node, its services created on
  another node under the node's names. ParameterService takes the node it serves as the node to
  create its services on; its use of that node (``get_name`` and ``create_service`` once, the
  node's public parameter methods through a weak reference) is not documented.
- :func:`log_line`: a line in a node's log (console, /rosout) without rclpy's search for the
  caller: ``RcutilsLogger.log`` runs ``inspect.getframeinfo`` and ``os.path.realpath`` on two
  frames or more at each call, 1.4 ms of the 1.8 ms a parameter set took the controller (the
  set is logged); the caller's frame gives the same name, file and line for microseconds.
- :func:`refuse_unavailable_transitions`: a lifecycle node's ``~/change_state`` answering
  success false for a transition its current state does not have, as rclcpp's does. rclpy's
  handler lets rcl's RCLError escape instead, which ends the process (``ros2 lifecycle set
  /controller activate`` while unconfigured); the service is ``_service_change_state`` and has
  no public hook.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from functools import partial
from typing import Any

import rclpy
from lifecycle_msgs.srv import ChangeState
from rclpy.impl.implementation_singleton import rclpy_implementation
from rclpy.impl.logging_severity import LoggingSeverity
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.lifecycle import LifecycleNodeMixin
from rclpy.node import Node
from rclpy.parameter_service import ParameterService
from rclpy.service import Service

Taker = Callable[[], tuple[Any, Any]]


def _missing(what: str, needed_for: str) -> RuntimeError:
    return RuntimeError(f"this rclpy ({rclpy.__file__}) has no {what}: piezo_control.ros."
                        f"rclpy_adapter needs another way to {needed_for}")


def launch_values(node: Node) -> dict[str, Any]:
    """The launch values of ``node``'s parameters, declared or not.

    Parameters
    ----------
    node : Node
        The node, as rclpy made it.

    Returns
    -------
    dict of str to value
        Each parameter's value from ``-p``, ``--params-file`` or the node's
        ``parameter_overrides``, by name: what a declaration of that name takes.

    Raises
    ------
    RuntimeError
        rclpy keeps them no longer where this reads them.
    """
    overrides = getattr(node, "_parameter_overrides", None)
    if not isinstance(overrides, Mapping):
        raise _missing("Node._parameter_overrides", "read a node's launch values")
    return {name: parameter.value for name, parameter in overrides.items()}


def request_taker(service: Service) -> Taker:
    """A call that takes one pending request of ``service``, with no executor.

    Parameters
    ----------
    service : Service
        A service that no executor spins.

    Returns
    -------
    callable
        ``take()``: ``(request, header)`` of the oldest pending request, ``(None, None)`` if none
        is pending. The caller answers with ``service.send_response(response, header)``.

    Raises
    ------
    RuntimeError
        rclpy's service handle takes requests no longer this way.
    """
    take = getattr(service.handle, "service_take_request", None)
    if take is None:
        raise _missing("Service.handle.service_take_request", "take a service's request")
    return partial(take, service.srv_type.Request)


def log_line(logger: RcutilsLogger, severity: LoggingSeverity, message: str) -> None:
    """``message`` in ``logger``'s log at ``severity``, if its level lets it through, as
    ``logger.log`` writes it, named for the caller's function, file and line.

    Parameters
    ----------
    logger : RcutilsLogger
        A node's logger (``node.get_logger()``).
    severity : LoggingSeverity
        The message's severity.
    message : str
        The line.

    Raises
    ------
    RuntimeError
        rclpy's C extension logs no longer this way.
    """
    enabled = getattr(rclpy_implementation, "rclpy_logging_logger_is_enabled_for", None)
    write = getattr(rclpy_implementation, "rclpy_logging_rcutils_log", None)
    if enabled is None or write is None:
        raise _missing("rclpy_logging_rcutils_log", "write a log line")
    if enabled(logger.name, severity):
        caller = sys._getframe(1)
        write(severity, logger.name, message, caller.f_code.co_name, caller.f_code.co_filename,
              caller.f_lineno)


def refuse_unavailable_transitions(node: LifecycleNodeMixin) -> None:
    """``node``'s ``~/change_state`` answers success false, logging a warning, for a transition
    its current state does not have.

    Parameters
    ----------
    node : LifecycleNodeMixin
        A lifecycle node with its communication interface.

    Raises
    ------
    RuntimeError
        rclpy keeps the service no longer where this finds it.
    """
    service = getattr(node, "_service_change_state", None)
    error_type = getattr(rclpy_implementation, "RCLError", None)
    if not isinstance(service, Service) or error_type is None:
        raise _missing("LifecycleNodeMixin._service_change_state or RCLError",
                       "refuse an unavailable transition")
    change = service.callback

    def change_or_refuse(request: ChangeState.Request,
                         response: ChangeState.Response) -> ChangeState.Response:
        try:
            return change(request, response)
        except error_type as error:
            label = request.transition.label or str(request.transition.id)
            node.get_logger().warning(f"transition {label} refused: {error}")
            response.success = False
            return response

    service.callback = change_or_refuse


class _HostedOn:
    """A node as ParameterService sees it: its parameters, with the services created on
    ``host`` under the node's full name."""

    def __init__(self, node: Node, host: Node) -> None:
        self._node = node
        self.create_service = host.create_service

    def get_name(self) -> str:
        return self._node.get_fully_qualified_name()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._node, name)


class HostedParameterServices:
    """rclpy's six standard parameter services of ``node``, created on ``host``.

    They carry ``node``'s names (``/ns/node/get_parameters``, ...) and act on ``node``'s
    parameters, as those of a node made with ``start_parameter_services=True`` do; ``host``
    holds them, so an executor that spins ``node`` does not answer them.

    Parameters
    ----------
    node : Node
        The node whose parameters they serve (made with ``start_parameter_services=False``).
    host : Node
        The node they are created on.
    """

    def __init__(self, node: Node, host: Node) -> None:
        self._stand_in = _HostedOn(node, host)  # ParameterService keeps a weak reference
        self._service = ParameterService(self._stand_in)
