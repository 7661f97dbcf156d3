"""The nodes' parameter services, answered by their loops between two samples.

rclpy's handling of one set request takes a few hundred microseconds of the process's one
thread. Served by the executor as it comes, it lands at any phase of the 1 kHz loop: one just
before a displacement sample delays that sample's command past the plant's wait. So no executor
spins the services: each node's six live on a hidden node of their own, and the loop takes their
requests itself when a sample's work is done (:func:`between_samples`: after the controller's
command in real time, after a deadline loop's tick, in a lockstep turn), or, when no loop says
so, after the executor's next callback (:class:`ServingExecutor`).
A thread of their own does not help: the GIL makes the loop wait for it (docs/performance.md).
"""


from __future__ import annotations

import time
from typing import Any

from rcl_interfaces.srv import (
    DescribeParameters,
    GetParameters,
    GetParameterTypes,
    ListParameters,
    SetParameters,
    SetParametersAtomically,
)
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_service import ParameterService

SETS = (SetParameters, SetParametersAtomically)
PARAMETER_SERVICES = (*SETS, DescribeParameters, GetParameters, GetParameterTypes, ListParameters)
# [s] Every request is taken between two samples at least this often, or, when no loop says it
# is between samples, after the executor's next callback at most twice as late. A take that
# finds nothing costs 3-11 us, so the sets are looked for at every sample only while they come.
SERVE_PERIOD = 2e-2
SETS_ACTIVE = 1.0  # [s] after a set, the sets are looked for at every sample this long
# [s] at most this often: once a 1 kHz sample however many nodes of the process call it, and
# only now and then in lockstep's fast samples
SAMPLE_SERVE_PERIOD = 5e-4

_hosts: list[ParameterRequests] = []
# time.monotonic() of the last look at every service, at the sets, of the last set taken and of
# the last between_samples
_last = {"all": 0.0, "sets": 0.0, "set_taken": -SETS_ACTIVE, "between": 0.0}


class _HostedOn:
    """A node as rclpy's ParameterService sees it: its parameters, with the services created on
    ``host`` under the node's full name."""

    def __init__(self, node: Node, host: Node) -> None:
        self._node = node
        self.create_service = host.create_service

    def get_name(self) -> str:
        return self._node.get_fully_qualified_name()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._node, name)


class ParameterRequests:
    """The standard parameter services of ``node`` (made with start_parameter_services False),
    on a hidden node that no executor spins: requests wait until :func:`between_samples` or
    :func:`now_and_then` takes them."""

    def __init__(self, node: Node) -> None:
        self.host = Node(f"_{node.get_name()}_parameter_services", namespace=node.get_namespace(),
                         context=node.context, start_parameter_services=False,
                         enable_rosout=False, use_global_arguments=False, parameter_overrides=[
                             Parameter("start_type_description_service", value=False)])
        self._hosted = _HostedOn(node, self.host)  # rclpy's service keeps a weak reference
        self._service = ParameterService(self._hosted)
        self.sets = [s for s in self.host.services if s.srv_type in SETS]
        self.services = [s for s in self.host.services if s.srv_type in PARAMETER_SERVICES]
        _hosts.append(self)

    def destroy(self) -> None:
        _hosts.remove(self)
        self.host.destroy_node()


def _serve(sets_only: bool) -> None:
    now = time.monotonic()
    _last["sets"] = now
    if not sets_only:
        _last["all"] = now
    for host in _hosts:
        for service in host.sets if sets_only else host.services:
            request, header = service.handle.service_take_request(service.srv_type.Request)
            if request is not None:
                if service.srv_type in SETS:
                    _last["set_taken"] = now
                service.send_response(service.callback(request, service.srv_type.Response()),
                                      header)


def between_samples() -> None:
    """A sample's work is done and the next is most of a period away: the requests due are
    answered now."""
    now = _last["between"] = time.monotonic()
    if now - _last["all"] >= SERVE_PERIOD:
        _serve(sets_only=False)
    elif (now - _last["set_taken"] < SETS_ACTIVE
          and now - _last["sets"] >= SAMPLE_SERVE_PERIOD):
        _serve(sets_only=True)


def now_and_then() -> None:
    """Every request answered, if no loop has done so between samples for two SERVE_PERIODs."""
    if time.monotonic() - max(_last["all"], _last["between"]) >= 2.0 * SERVE_PERIOD:
        _serve(sets_only=False)


class ServingExecutor:
    """The process's executor, answering parameter requests now and then after a spin."""

    def __init__(self, executor: Executor) -> None:
        self.executor = executor

    def spin_once(self, timeout_sec: float | None = None) -> None:
        self.executor.spin_once(timeout_sec=timeout_sec)
        now_and_then()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.executor, name)
