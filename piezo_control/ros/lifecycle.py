"""Managed (lifecycle) versions of the loop's nodes, as rclpy's LifecycleNode: the executables
``plant_managed`` and ``controller_managed``, driven by ``ros2 lifecycle set`` or launch_ros.

- unconfigured: the node, its parameters (launch values checked, sets validated and kept) and
  its lifecycle services; no topics.
- configure: the runtime of the parameters' values (compiled), its topics, services, timers
  and, for the plant, its loop; the node is then inactive.
- activate: the runtime runs (the controller's law, the plant's stage under the commands).
- deactivate: a safe stop: the controller outputs its safe output (0 V) for every sample and
  every watchdog check, the law and its learning wait; the plant's stage holds 0 V, ignores the
  commands and publishes no sample. Parameter sets still apply; activate resumes bumplessly.
- cleanup, shutdown: the runtime and what configure made are destroyed (the controller says
  its safe output first); the parameters keep their values.

What inactive means is the runtimes' (``activate``, ``deactivate``); this only wires the
transitions. Managed nodes run on the wall clock: lockstep (sim time) is for the unmanaged
executables, whose episodes start on their own.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from rclpy.lifecycle import LifecycleNodeMixin, LifecycleState, TransitionCallbackReturn

from piezo_control.params.config import Config
from piezo_control.ros.executor import IDLE_TIMEOUT, PiezoNode, StopFlag
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.parameter_requests import ServingExecutor
from piezo_control.ros.parameters import accept_parameter_sets, declare_parameters
from piezo_control.ros.rclpy_adapter import refuse_unavailable_transitions
from piezo_control.ros.realtime import on_deadlines

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


class Until:
    """A stop flag for one configured loop: set by the process's stop or once the loop is
    gone (cleanup)."""

    def __init__(self, stop: StopFlag, running: Callable[[], bool]) -> None:
        self.stop = stop
        self.running = running

    def __bool__(self) -> bool:
        return bool(self.stop) or not self.running()


class ManagedNode(LifecycleNodeMixin):
    """Mixed in before a node class whose ``build(config, active)`` makes its runtime and
    entities (the module docstring): ``class ManagedPlantNode(ManagedNode, PlantNode)``.

    Parameters
    ----------
    hub : Hub, optional
        As PiezoNode's.
    """

    NAME: str  # the node's name
    CONFIG: type[Config]  # its configuration
    runtime: Any  # the runtime build() makes; None unconfigured
    configuration: object | None = None  # a token per configure; None unconfigured
    building = False  # within build(): what is made now is the configuration's

    def __init__(self, hub: Hub | None = None) -> None:
        PiezoNode.__init__(self, self.NAME, hub)
        LifecycleNodeMixin.__init__(self)
        refuse_unavailable_transitions(self)  # rclpy's handler would end the process
        self.runtime = None
        self.parameters = declare_parameters(self, self.CONFIG)  # the values, unconfigured
        self.built: dict[str, list[Any]] = {}  # what configure made, by kind, for cleanup
        accept_parameter_sets(self, self.CONFIG, self._on_parameters)

    def _on_parameters(self, changes: dict[str, Any]) -> None:
        if self.runtime is not None:
            self.runtime.configure(changes)
        else:
            self.parameters = self.parameters.with_changes(changes)

    def on_configure(self, state: LifecycleState) -> TransitionCallbackReturn:
        if not on_deadlines(self):
            self.get_logger().error("a managed node runs on the wall clock: lockstep and sim"
                                    " time are for the unmanaged executables")
            return FAILURE
        before = self._entities()
        self.configuration = object()
        self.hub = Hub()  # a fresh one: the old topics are gone
        self.building = True
        try:
            self.build(self.parameters, active=False)
        finally:  # a build that raised is torn down by on_error
            self.building = False
            self.built = {kind: [e for e in entities if e not in before[kind]]
                          for kind, entities in self._entities().items()}
        self.get_logger().info("configured: inactive until activated")
        return SUCCESS

    def on_activate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.runtime.activate()
        return SUCCESS

    def on_deactivate(self, state: LifecycleState) -> TransitionCallbackReturn:
        self.runtime.deactivate()
        self.held()
        return SUCCESS

    def on_cleanup(self, state: LifecycleState) -> TransitionCallbackReturn:
        self._tear_down()
        return SUCCESS

    def on_shutdown(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.runtime is not None:
            if self.runtime.active:
                self.on_deactivate(state)
            self._tear_down()
        return SUCCESS

    def on_error(self, state: LifecycleState) -> TransitionCallbackReturn:
        if self.runtime is not None and self.runtime.active:
            self.on_deactivate(state)
        self._tear_down()
        return SUCCESS  # back to unconfigured

    def held(self) -> None:
        """Called once deactivated: say the safe output at once (the controller)."""

    def _tear_down(self) -> None:
        """Destroy the runtime and the entities configure made; keep the parameters' values."""
        if self.runtime is not None:
            self.parameters = self.runtime.config
        self.configuration = None
        self.runtime = None
        self.loop = None
        destroy = {"publishers": self.destroy_publisher, "subscriptions": self.destroy_subscription,
                   "services": self.destroy_service, "clients": self.destroy_client,
                   "timers": self.destroy_timer}
        for kind, entities in self.built.items():
            for entity in entities:
                destroy[kind](entity)
        self.built = {}

    # The callbacks of what configure makes run only in that configuration: the executor may
    # still deliver an event of an entity cleanup destroyed (EventsExecutor queues them).
    def create_subscription(self, msg_type: type, topic: str, callback: Callable[[Any], None],
                            *args: Any, **options: Any) -> Any:
        return super().create_subscription(msg_type, topic, self._in_configuration(callback),
                                           *args, **options)

    def create_timer(self, period: float, callback: Callable[[], None], *args: Any,
                     **options: Any) -> Any:
        return super().create_timer(period, self._in_configuration(callback), *args, **options)

    def create_service(self, srv_type: type, name: str, callback: Callable[[Any, Any], Any],
                       **options: Any) -> Any:
        configuration = self.configuration

        def served(request: Any, response: Any) -> Any:
            if self.configuration is configuration:
                return callback(request, response)
            return response  # unanswered fields: success false
        return super().create_service(srv_type, name, served if self.building else callback,
                                      **options)

    def _in_configuration(self, callback: Callable[..., None]) -> Callable[..., None]:
        if not self.building:  # rclpy's own (the /clock subscription), the node's for life
            return callback
        configuration = self.configuration

        def called(*args: Any) -> None:
            if self.configuration is configuration:
                callback(*args)
        return called

    def _entities(self) -> dict[str, list[Any]]:
        return {"publishers": list(self.publishers), "subscriptions": list(self.subscriptions),
                "services": list(self.services), "clients": list(self.clients),
                "timers": list(self.timers)}

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Serve callbacks (the transitions among them); while configured with a loop, run it.
        """
        while not stop:
            loop = self.loop
            if loop is None:
                executor.spin_once(timeout_sec=IDLE_TIMEOUT)
            else:
                loop.run(executor, Until(stop, lambda: self.loop is loop))
