"""plant_managed: the plant as a managed (lifecycle) node; see piezo_control.ros.lifecycle.

Configured, its loop runs with the stage at 0 V and publishes no sample; active, it is the
plant (nodes/plant.py) on the wall clock.
"""

from __future__ import annotations

from piezo_control.plant.config import PlantConfig
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.lifecycle import ManagedNode
from piezo_control.ros.nodes.plant import PlantNode


class ManagedPlantNode(ManagedNode, PlantNode):
    """The plant, its transitions ManagedNode's."""

    NAME = "plant"
    CONFIG = PlantConfig


def main(args: list[str] | None = None) -> int:
    """Run the managed plant until SIGINT or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((ManagedPlantNode,), args, executable="plant")


if __name__ == "__main__":
    raise SystemExit(main())
