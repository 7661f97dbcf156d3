"""controller_managed: the controller as a managed (lifecycle) node; see
piezo_control.ros.lifecycle.

Configured or deactivated, it publishes its safe output (0 V) for every displacement sample and
every watchdog check, the law waiting; active, it is the controller (nodes/controller.py).
"""

from __future__ import annotations

from piezo_control.control.config import ControllerConfig
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.lifecycle import ManagedNode
from piezo_control.ros.nodes.controller import ControllerNode


class ManagedControllerNode(ManagedNode, ControllerNode):
    """The controller, its transitions ManagedNode's."""

    NAME = "controller"
    CONFIG = ControllerConfig

    def held(self) -> None:
        """The safe output at once, not at the next watchdog check."""
        self._check_watchdog()


def main(args: list[str] | None = None) -> int:
    """Run the managed controller until SIGINT or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((ManagedControllerNode,), args, executable="controller")


if __name__ == "__main__":
    raise SystemExit(main())
