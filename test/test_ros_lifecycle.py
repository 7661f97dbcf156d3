"""The managed plant and controller (plant_managed, controller_managed) over real DDS, driven
through their lifecycle services as `ros2 lifecycle set` and launch_ros drive them:
unconfigured -> configure -> activate tracks; deactivate is a safe stop (the controller says
0 V again and again, the plant's diagnostics say it holds 0 V); activate again tracks without a
jump; cleanup takes the topics away. The reference generator is the unmanaged one.

Real processes on a ROS domain of their own (no other test's /plant or /controller)."""

from __future__ import annotations

import random
from pathlib import Path

import numpy as np
from ros_helpers import PI_LOOP, ROOT, STARTUP_TIMEOUT, TopicLog, after_plant_stalls
from test_ros_loop import RMS_BOUND, SETTLE

TRANSITION_TIMEOUT = 120.0  # [s] configure compiles (the disk cache may be cold) on 2 loaded CPUs
TRACK = 3.0  # [s] of tracking recorded per active phase


class Lifecycle:
    """ChangeState and GetState of the managed nodes, through a RosClient."""

    def __init__(self, client: object) -> None:
        self.client = client

    def state(self, node: str) -> str:
        from lifecycle_msgs.srv import GetState

        return self.client.call(GetState, f"/{node}/get_state", GetState.Request(),
                                timeout=STARTUP_TIMEOUT).current_state.label

    def change(self, node: str, transition: int) -> bool:
        """Whether the transition succeeded; sent once (a second would be refused)."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        request = ChangeState.Request(transition=Transition(id=transition))
        return self.client.call(ChangeState, f"/{node}/change_state", request,
                                timeout=TRANSITION_TIMEOUT, attempts=1).success


def test_managed_loop_through_its_lifecycle(ros_env: dict[str, str], tmp_path: Path) -> None:
    from diagnostic_msgs.msg import DiagnosticArray
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import GetAvailableTransitions
    from std_msgs.msg import Float64

    from piezo_control.ros.client import RosClient
    from piezo_control.ros.processes import start_node, stop

    domain = random.randint(201, 232)  # not the session's: no other test's nodes
    env = dict(ros_env, ROS_DOMAIN_ID=str(domain))
    params = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
    nodes = [start_node("reference_generator", params, env, tmp_path / "reference.log"),
             start_node("plant_managed", params, env, tmp_path / "plant.log"),
             start_node("controller_managed", [*params, *PI_LOOP], env,
                        tmp_path / "controller.log")]
    client = RosClient("piezo_lifecycle_test", domain_id=domain)
    lifecycle = Lifecycle(client)
    try:
        commands: list[float] = []
        client.node.create_subscription(Float64, "/voltage_command",
                                        lambda m: commands.append(m.data), 1000)
        diagnostics: dict[str, str] = {}  # node -> its latest message

        def diagnosed(msg: DiagnosticArray) -> None:
            diagnostics.update((status.name, status.message) for status in msg.status)

        client.node.create_subscription(DiagnosticArray, "/diagnostics", diagnosed, 100)
        state = TopicLog(client, "/controller_state")

        # unconfigured: the lifecycle services, the parameters, no topics
        assert lifecycle.state("plant") == lifecycle.state("controller") == "unconfigured"
        transitions = client.call(GetAvailableTransitions,
                                  "/controller/get_available_transitions",
                                  GetAvailableTransitions.Request(), timeout=STARTUP_TIMEOUT)
        assert {t.transition.label for t in transitions.available_transitions} == {
            "configure", "shutdown"}
        assert not lifecycle.change("controller", Transition.TRANSITION_ACTIVATE)  # refused
        assert client.node.count_publishers("/voltage_command") == 0
        assert client.node.count_publishers("/displacement") == 0
        client.set_or_raise("/controller", {"ki": 4.0e6})  # kept for configure
        [(successful, reason)] = client.set_parameters("/controller", {"k1": float("nan")})
        assert not successful and reason  # validated as when configured

        # configure: the runtimes, compiled; inactive, the controller says 0 V
        for node in ("plant", "controller"):
            assert lifecycle.change(node, Transition.TRANSITION_CONFIGURE)
            assert lifecycle.state(node) == "inactive"
        assert client.get_parameters("/controller", ["ki"]) == {"ki": 4.0e6}
        assert client.spin_until(lambda: len(commands) > 50, STARTUP_TIMEOUT)
        assert set(commands) == {0.0}
        assert state.rows == [] or {row[1 + state.names.index("command")]
                                    for row in state.rows} == {0.0}

        # activate: the loop tracks
        for node in ("plant", "controller"):
            assert lifecycle.change(node, Transition.TRANSITION_ACTIVATE)
            assert lifecycle.state(node) == "active"
        assert client.spin_until(lambda: len(state.rows) > 2000, STARTUP_TIMEOUT)
        assert tracking_rms(client, state) < RMS_BOUND["pi"]

        # deactivate the controller: 0 V, said again and again, the law waits
        assert lifecycle.change("controller", Transition.TRANSITION_DEACTIVATE)
        assert lifecycle.state("controller") == "inactive"
        assert client.spin_until(lambda: commands[-50:] == [0.0] * 50, STARTUP_TIMEOUT)
        del commands[:]
        assert client.spin_until(lambda: len(commands) > 500, STARTUP_TIMEOUT)
        assert set(commands) == {0.0}
        assert client.spin_until(
            lambda: diagnostics.get("/controller", "").startswith("inactive: holding 0 V"),
            STARTUP_TIMEOUT)
        # parameter sets still apply while inactive
        client.set_or_raise("/controller", {"ki": 4.167e6})
        assert client.get_parameters("/controller", ["ki"]) == {"ki": 4.167e6}

        # deactivate the plant: its stage holds 0 V, it says so
        assert lifecycle.change("plant", Transition.TRANSITION_DEACTIVATE)
        assert lifecycle.state("plant") == "inactive"
        assert client.spin_until(
            lambda: diagnostics.get("/plant") == "inactive: the stage holds 0 V", STARTUP_TIMEOUT)

        # activate again: from the 0 V the stage got, without a jump, then tracking
        assert lifecycle.change("plant", Transition.TRANSITION_ACTIVATE)
        state.take()
        assert client.spin_until(lambda: len(state.rows) > 200, STARTUP_TIMEOUT)  # answered 0 V
        assert lifecycle.change("controller", Transition.TRANSITION_ACTIVATE)
        assert client.spin_until(lambda: len(state.rows) > 1200, STARTUP_TIMEOUT)
        stamps, values = state.take()
        command = values["command"]
        running = np.flatnonzero(command != 0.0)
        assert running.size > 500
        first = running[0]
        assert first > 0 and np.all(command[:first] == 0.0)  # the held 0 V up to the resume
        # the frozen integrator would give volts at once (the sine's +/-3.4 V); resumed, the
        # law's first output and its steps per sample period stay small
        assert abs(command[first]) < 0.5
        periods = np.maximum(1.0, np.round(np.diff(stamps[first - 1:]) / 1e-3))
        assert np.max(np.abs(np.diff(command[first - 1:])) / periods) < 0.5
        assert tracking_rms(client, state) < RMS_BOUND["pi"]

        # deactivate and clean up: unconfigured, the topics gone; configure works again
        for node in ("controller", "plant"):
            assert lifecycle.change(node, Transition.TRANSITION_DEACTIVATE)
            assert lifecycle.change(node, Transition.TRANSITION_CLEANUP)
            assert lifecycle.state(node) == "unconfigured"
        assert client.spin_until(
            lambda: (client.node.count_publishers("/voltage_command")
                     + client.node.count_publishers("/displacement")) == 0, STARTUP_TIMEOUT)
        assert client.get_parameters("/controller", ["ki"]) == {"ki": 4.167e6}
        assert lifecycle.change("controller", Transition.TRANSITION_CONFIGURE)
        assert lifecycle.state("controller") == "inactive"
    finally:
        client.close()
        codes = [stop(node) for node in nodes]
    logs = "\n".join(f"--- {p.name}\n{p.read_text()}" for p in sorted(tmp_path.glob("*.log")))
    assert codes == [0, 0, 0], logs


def tracking_rms(client: object, state: TopicLog) -> float:
    """The RMS tracking error over TRACK s of controller_state, SETTLE s dropped."""
    state.take()
    client.spin_for(TRACK)
    stamps, values = state.take()
    keep = (stamps >= stamps[0] + SETTLE) & ~after_plant_stalls(stamps)
    return float(np.sqrt(np.mean(values["error"][keep] ** 2)))
