"""The nodes' parameter services, answered by their loops between two samples.

rclpy's handling of one set request takes a few hundred microseconds of the process's one
thread. Served by the executor as it comes, it lands at any phase of the 1 kHz loop: one just
before a displacement sample delays that sample's command past the plant's wait. So no executor
spins the services: each node's six live on a hidden node of their own, and the loop takes their
requests itself when a sample's work is done (:meth:`ServingExecutor.between_samples`: after the
controller's command in real time, after a deadline loop's tick, in a lockstep turn), or, when
no loop says so, after the executor's next callback (:meth:`ServingExecutor.spin_once`).
A thread of their own does not help: the GIL makes the loop wait for it (docs/performance.md).
A set refused for a string given to a float parameter says how to write the float
(:func:`~piezo_control.ros.parameters.wrong_type_reason`).

The requests are the executor's: the nodes added to one ServingExecutor (all those of a
process, composed or not) are looked at together, at most once a sample however many of them
call it.
"""


from __future__ import annotations

import time
from typing import TYPE_CHECKING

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

from piezo_control.ros.parameters import wrong_type_reason
from piezo_control.ros.rclpy_adapter import HostedParameterServices, request_taker

if TYPE_CHECKING:
    from piezo_control.ros.executor import PiezoNode

SETS = (SetParameters, SetParametersAtomically)
PARAMETER_SERVICES = (*SETS, DescribeParameters, GetParameters, GetParameterTypes, ListParameters)
# [s] Every request is taken between two samples at least this often, or, when no loop says it
# is between samples, after the executor's next callback at most twice as late. A take that
# finds nothing costs 3-11 us, so the sets are looked for at every sample only while they come.
SERVE_PERIOD = 2e-2
SETS_ACTIVE = 1.0  # [s] after a set, the sets are looked for at every sample this long
# [s] a look answers requests for this long at most (one at least): a set takes the controller
# about 0.25 ms, so a look stays well inside the 1 ms period
ANSWER_BUDGET = 3e-4
# [s] at most this often: once a 1 kHz sample however many nodes of the process call it, and
# only now and then in lockstep's fast samples
SAMPLE_SERVE_PERIOD = 5e-4


class ParameterRequests:
    """The standard parameter services of a node, on a hidden node that no executor spins.

    Parameters
    ----------
    node : Node
        The node whose parameters they serve, made with ``start_parameter_services=False``.
    """

    def __init__(self, node: Node) -> None:
        self.node = node
        self.host = Node(f"_{node.get_name()}_parameter_services", namespace=node.get_namespace(),
                         context=node.context, start_parameter_services=False,
                         enable_rosout=False, use_global_arguments=False, parameter_overrides=[
                             Parameter("start_type_description_service", value=False)])
        self._hosted = HostedParameterServices(node, self.host)
        services = [s for s in self.host.services if s.srv_type in PARAMETER_SERVICES]
        self._all = [(request_taker(s), s) for s in services]
        self._sets = [(take, s) for take, s in self._all if s.srv_type in SETS]
        # [s] time.monotonic() until when each set service is looked at in a look at the sets
        self._set_active_until = {s: 0.0 for _, s in self._sets}

    def answer(self, sets_only: bool, now: float) -> bool:
        """Answer the requests pending at each service: the oldest, then more while
        ANSWER_BUDGET lasts (a backlog, after the loop fell behind, drains at several a look).

        Parameters
        ----------
        sets_only : bool
            Look only at the set services that had a request in the last SETS_ACTIVE (a storm
            of one kind of set takes nothing from the other's service at every sample).
        now : float
            [s] time.monotonic() of the look.

        Returns
        -------
        bool
            Whether a set request was among those answered.
        """
        set_taken = False
        end = time.perf_counter() + ANSWER_BUDGET
        for take, service in self._sets if sets_only else self._all:
            if sets_only and self._set_active_until[service] <= now:
                continue
            while (taken := take())[0] is not None:
                request, header = taken
                response = service.callback(request, service.srv_type.Response())
                if service.srv_type in SETS:
                    set_taken = True
                    self._set_active_until[service] = now + SETS_ACTIVE
                    self._explain(request, response)
                service.send_response(response, header)
                if time.perf_counter() >= end:
                    break
        return set_taken

    def _explain(self, request: SetParameters.Request,
                 response: SetParameters.Response | SetParametersAtomically.Response) -> None:
        """A refusal of a string for a float parameter says how to write the float."""
        if isinstance(response, SetParametersAtomically.Response):  # one result: the first
            if response.result.successful:
                return
            reasons = (wrong_type_reason(self.node, p) for p in request.parameters)
            pairs = [(response.result, next((r for r in reasons if r is not None), None))]
        else:
            pairs = [(result, wrong_type_reason(self.node, p))
                     for result, p in zip(response.results, request.parameters)
                     if not result.successful]
        for result, reason in pairs:
            if reason is not None and result.reason.startswith("Wrong parameter type"):
                result.reason = reason

    def destroy(self) -> None:
        """Destroy the hidden node and its services."""
        self.host.destroy_node()


class ServingExecutor:
    """An rclpy executor that also answers the parameter requests of the nodes added to it.

    No ``__getattr__`` forwarding to the executor: on a class that has one, every attribute
    read takes CPython's slow path, and :meth:`between_samples` runs at every sample.

    Parameters
    ----------
    executor : Executor
        The executor that spins the nodes (main's EventsExecutor).
    """

    def __init__(self, executor: Executor) -> None:
        self.executor = executor
        self.requests: list[ParameterRequests] = []
        # time.monotonic() of the last between_samples, and when to look at every service next,
        # at the sets next, and until when (a second after a set) they are looked for at every
        # sample: deadlines, so a sample's check is a comparison or two
        self._between = 0.0
        self._next_look = 0.0
        self._next_sets_look = 0.0
        self._sets_active_until = 0.0

    def add_node(self, node: PiezoNode) -> None:
        """Spin ``node`` and answer its parameter requests (``node.serving`` is this from now).

        Parameters
        ----------
        node : PiezoNode
            The node, with its ParameterRequests.
        """
        self.executor.add_node(node)
        self.requests.append(node.parameter_requests)
        node.serving = self

    def stop_serving(self, node: PiezoNode) -> None:
        """Answer ``node``'s parameter requests no longer (it is being destroyed).

        Parameters
        ----------
        node : PiezoNode
            A node added before.
        """
        self.requests.remove(node.parameter_requests)
        node.serving = None

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """The executor's ``spin_once``, then every request answered if no loop has done so
        between samples for two SERVE_PERIODs.

        Parameters
        ----------
        timeout_sec : float, optional
            [s] the longest wait for a callback; None: until one comes.
        """
        self.executor.spin_once(timeout_sec=timeout_sec)
        if time.monotonic() >= max(self._next_look, self._between + SERVE_PERIOD) + SERVE_PERIOD:
            self._answer(sets_only=False)

    def between_samples(self) -> None:
        """A sample's work is done and the next is most of a period away: the requests due are
        answered now."""
        now = self._between = time.monotonic()
        if now >= self._next_look:
            self._answer(sets_only=False)
        elif self._next_sets_look <= now < self._sets_active_until:
            self._answer(sets_only=True)

    def _answer(self, sets_only: bool) -> None:
        now = time.monotonic()
        self._next_sets_look = now + SAMPLE_SERVE_PERIOD
        if not sets_only:
            self._next_look = now + SERVE_PERIOD
        for requests in self.requests:
            if requests.answer(sets_only, now):
                self._sets_active_until = now + SETS_ACTIVE

    def shutdown(self) -> None:
        """Shut the executor down."""
        self.executor.shutdown()
