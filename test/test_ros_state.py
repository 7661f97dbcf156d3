"""The ROS shell keeps no state of its own outside a node, an executor or a composition: two of
each in one process do not meet, and no module of piezo_control.ros holds any."""

from __future__ import annotations

import ast
import time
from pathlib import Path

from test_ros_intra_process import FakeNode

from piezo_control.ros import intra_process
from piezo_control.ros.parameter_requests import (
    SAMPLE_SERVE_PERIOD,
    ServingExecutor,
)

ROS = Path(__file__).resolve().parent.parent / "piezo_control" / "ros"
MUTABLE = {"dict", "list", "set", "defaultdict", "deque", "WeakKeyDictionary",
           "WeakValueDictionary", "WeakSet"}


class Requests:
    """A node's parameter requests: counts the looks, says whether a set was among them."""

    def __init__(self, set_pending: bool = False) -> None:
        self.looks: list[bool] = []  # sets_only of each look
        self.set_pending = set_pending

    def answer(self, sets_only: bool, now: float) -> bool:
        self.looks.append(sets_only)
        taken, self.set_pending = self.set_pending, False
        return taken


class Node:
    serving = None

    def __init__(self, set_pending: bool = False) -> None:
        self.parameter_requests = Requests(set_pending)


class Executor:
    def __init__(self) -> None:
        self.nodes: list[Node] = []

    def add_node(self, node: Node) -> None:
        self.nodes.append(node)


def test_each_executor_answers_its_own_nodes_on_its_own_timing():
    a, b = ServingExecutor(Executor()), ServingExecutor(Executor())
    first, second = Node(set_pending=True), Node()
    a.add_node(first)
    b.add_node(second)
    assert first.serving is a and second.serving is b
    a.between_samples()
    assert first.parameter_requests.looks == [False] and second.parameter_requests.looks == []
    b.between_samples()  # a's look just now does not put b's off
    assert second.parameter_requests.looks == [False]
    time.sleep(2 * SAMPLE_SERVE_PERIOD)
    a.between_samples()  # a took a set: it looks at the sets at every sample for a while
    b.between_samples()  # b did not
    assert first.parameter_requests.looks == [False, True]
    assert second.parameter_requests.looks == [False]
    a.stop_serving(first)
    assert first.serving is None and a.requests == []


def test_each_composition_hands_over_among_its_own_nodes():
    FakeNode.graph.clear()
    one, other = intra_process.Hub(["displacement"]), intra_process.Hub(["displacement"])
    heard: list[tuple[str, bytes]] = []
    publisher = one.create_publisher(FakeNode(), object, "displacement", 10)
    for name, hub in (("one", one), ("other", other)):
        hub.create_subscription(FakeNode(), object, "displacement",
                                lambda data, values=None, name=name: heard.append((name, data)),
                                10)
    publisher.publish(b"x0")
    assert heard == [("one", b"x0")]


def test_no_module_of_ros_holds_mutable_state():
    """No ``global`` statement, and no module-level name but ``__all__`` bound to a mutable
    container (a constant table is a MappingProxyType): state belongs to a node, an executor
    or a composition."""
    found = []
    for path in sorted(ROS.rglob("*.py")):
        tree = ast.parse(path.read_text())
        found += [f"{path.name}:{node.lineno} global" for node in ast.walk(tree)
                  if isinstance(node, ast.Global)]
        for statement in tree.body:
            if isinstance(statement, ast.Assign):
                targets, value = statement.targets, statement.value
            elif isinstance(statement, ast.AnnAssign) and statement.value is not None:
                targets, value = [statement.target], statement.value
            else:
                continue
            names = [t.id for t in targets if isinstance(t, ast.Name) and t.id != "__all__"]
            called = value.func if isinstance(value, ast.Call) else None
            mutable = (isinstance(value, (ast.Dict, ast.List, ast.Set, ast.DictComp,
                                          ast.ListComp, ast.SetComp))
                       or isinstance(called, ast.Name) and called.id in MUTABLE
                       or isinstance(called, ast.Attribute) and called.attr in MUTABLE)
            if mutable and names:
                found.append(f"{path.name}:{statement.lineno} {', '.join(names)}")
    assert not found, f"module-level state in piezo_control.ros: {found}"
