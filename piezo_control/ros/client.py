"""A small rclpy client of the nodes' standard services: what `ros2 param`/`ros2 service` do."""

from __future__ import annotations

import logging
import time
from collections.abc import Callable, Mapping
from typing import Any

import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters, SetParametersAtomically
from rclpy.context import Context
from rclpy.executors import TimeoutException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from std_srvs.srv import Trigger

LOG = logging.getLogger(__name__)  # each request sent again: a WARNING (the suite fails on one)
LOG.addHandler(logging.NullHandler())  # printed only where the caller configures logging


def to_parameter_value(value: Any) -> ParameterValue:
    """A Python value as a ParameterValue of the matching type.

    Parameters
    ----------
    value : bool, int, float or str
        The value (bool is tried before int: a bool is an int).

    Returns
    -------
    ParameterValue
        The value with its type.

    Raises
    ------
    TypeError
        A value of another type.
    """
    if isinstance(value, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=value)
    if isinstance(value, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    if isinstance(value, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    if isinstance(value, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value)
    raise TypeError(f"unsupported parameter value {value!r}")


def from_parameter_value(value: ParameterValue) -> Any:
    """The Python value of a ParameterValue.

    Parameters
    ----------
    value : ParameterValue
        A bool, integer, double or string value, or one not set.

    Returns
    -------
    bool, int, float, str or None
        The value; None if it is not set or of another type (arrays, bytes).
    """
    fields = {ParameterType.PARAMETER_BOOL: "bool_value",
              ParameterType.PARAMETER_INTEGER: "integer_value",
              ParameterType.PARAMETER_DOUBLE: "double_value",
              ParameterType.PARAMETER_STRING: "string_value",
              ParameterType.PARAMETER_NOT_SET: None}
    name = fields.get(value.type)
    return None if name is None else getattr(value, name)


class RosClient:
    """One node and one reused EventsExecutor, spun with spin_once (see ros/executor.py).

    Parameters
    ----------
    name : str, optional
        The client node's name.
    domain_id : int, optional
        A ROS domain for a context of the client's own (several clients in one process can
        then talk to separate sets of nodes); None: the process's default context, initialised
        if it is not.
    """

    def __init__(self, name: str = "piezo_client", domain_id: int | None = None) -> None:
        self.context: Context | None = None
        if domain_id is not None:
            self.context = Context()
            rclpy.init(context=self.context, domain_id=domain_id)
        elif not rclpy.ok():
            rclpy.init()
        self.node = Node(name, context=self.context)
        self.executor = EventsExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._clients: dict[tuple[type, str], Any] = {}

    def close(self) -> None:
        """Shut the executor down, destroy the node and the client's own context."""
        self.executor.shutdown()
        self.node.destroy_node()
        if self.context is not None:
            self.context.try_shutdown()

    def spin_for(self, seconds: float) -> None:
        """Serve callbacks for ``seconds`` [s]."""
        deadline = time.monotonic() + seconds
        while (left := deadline - time.monotonic()) > 0:
            self.spin_once(min(left, 0.05))

    def spin_once(self, timeout: float) -> None:
        """Serve the next callback, waiting up to ``timeout`` [s] for one."""
        try:
            self.executor.spin_once(timeout_sec=timeout)
        except TimeoutException:
            pass

    def spin_until(self, done: Callable[[], bool], timeout: float) -> bool:
        """Serve callbacks until ``done()``.

        Parameters
        ----------
        done : callable
            The condition, checked between callbacks.
        timeout : float
            [s] the longest wait.

        Returns
        -------
        bool
            Whether ``done()`` came true in time.
        """
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            self.spin_once(0.01)
        return True

    def _client(self, kind: type, service: str) -> Any:
        key = (kind, service)
        if key not in self._clients:
            self._clients[key] = self.node.create_client(kind, service)
        return self._clients[key]

    def service_ready(self, kind: type, service: str) -> bool:
        """Whether a server of the service is matched.

        Parameters
        ----------
        kind : type
            The service type.
        service : str
            Its name.

        Returns
        -------
        bool
            Whether a request sent now can reach it.
        """
        return self._client(kind, service).service_is_ready()

    def call(self, kind: type, service: str, request: Any, timeout: float = 5.0,
             attempts: int = 2) -> Any:
        """The service's response to ``request``.

        A request whose answer does not come is sent again (up to ``attempts`` in all): the
        reply path can match after the request path, and a reply sent before it is lost. Only
        for requests that may run twice. Each request sent again is logged (a WARNING of this
        module's logger: the test suite fails a test that needed one).

        Parameters
        ----------
        kind : type
            The service type.
        service : str
            Its name.
        request : object
            The request.
        timeout : float, optional
            [s] for the service to appear, and for each answer.
        attempts : int, optional
            How many times the request is sent at most.

        Returns
        -------
        object
            The response.

        Raises
        ------
        TimeoutError
            The service did not appear, or did not answer.
        """
        client = self._client(kind, service)
        if not self.spin_until(client.service_is_ready, timeout):
            raise TimeoutError(f"service {service} is not available")
        for attempt in range(attempts):
            if attempt:
                LOG.warning("%s: no answer in %g s: the request is sent again", service, timeout)
            future = client.call_async(request)
            if self.spin_until(future.done, timeout):
                return future.result()
            client.remove_pending_request(future)
        raise TimeoutError(f"service {service} did not answer {attempts} times in {timeout} s")

    def set_parameters(self, node: str, values: Mapping[str, Any],
                       atomically: bool = False) -> list[tuple[bool, str]]:
        """Set parameters of a node, as ``ros2 param set`` does.

        Parameters
        ----------
        node : str
            The node's full name.
        values : mapping of str to value
            The values by parameter name.
        atomically : bool, optional
            All or none, through ``set_parameters_atomically``.

        Returns
        -------
        list of (bool, str)
            (successful, reason) per parameter; one shared result when atomic.
        """
        params = [Parameter(name=name, value=to_parameter_value(value))
                  for name, value in values.items()]
        if atomically:
            result = self.call(SetParametersAtomically, f"{node}/set_parameters_atomically",
                               SetParametersAtomically.Request(parameters=params)).result
            return [(result.successful, result.reason)]
        response = self.call(SetParameters, f"{node}/set_parameters",
                             SetParameters.Request(parameters=params))
        return [(r.successful, r.reason) for r in response.results]

    def set_or_raise(self, node: str, values: Mapping[str, Any], atomically: bool = False) -> None:
        """:meth:`set_parameters`, raising for a refused one.

        Parameters
        ----------
        node : str
            The node's full name.
        values : mapping of str to value
            The values by parameter name.
        atomically : bool, optional
            All or none.

        Raises
        ------
        ValueError
            A set refused: the node, the parameter(s) and the reason.
        """
        names = [", ".join(values)] if atomically else list(values)
        for (ok, reason), name in zip(self.set_parameters(node, values, atomically), names):
            if not ok:
                raise ValueError(f"{node}: setting {name} failed: {reason}")

    def get_parameters(self, node: str, names: list[str]) -> dict[str, Any]:
        """Parameters of a node, as ``ros2 param get`` does.

        Parameters
        ----------
        node : str
            The node's full name.
        names : list of str
            The parameters.

        Returns
        -------
        dict of str to value
            Each value by name (None if not set).
        """
        response = self.call(GetParameters, f"{node}/get_parameters",
                             GetParameters.Request(names=names))
        return {name: from_parameter_value(v) for name, v in zip(names, response.values)}

    def trigger(self, service: str, attempts: int = 2) -> str:
        """Call a std_srvs/Trigger service.

        Parameters
        ----------
        service : str
            Its name.
        attempts : int, optional
            How many times the request is sent at most (see :meth:`call`).

        Returns
        -------
        str
            The response's message.

        Raises
        ------
        RuntimeError
            The service answered that it failed.
        """
        response = self.call(Trigger, service, Trigger.Request(), attempts=attempts)
        if not response.success:
            raise RuntimeError(f"{service} failed: {response.message}")
        return response.message
