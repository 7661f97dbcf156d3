"""lockstep_loop: the plant, the controller and the reference generator of a lockstep run in one
process, on one executor, as rclcpp composes components in a container.

Each is the node ``ros2 run`` starts alone, with its names, parameters, services and topics, and
every message still goes through DDS (Fast DDS hands it over inside the process, no transport),
so a run is the three-process run bit for bit. What it saves are the wake-ups and context
switches of three processes passing each sample on, which is most of a lockstep period (see
docs/performance.md). The plant needs ``clock_mode: lockstep`` and the others
``use_sim_time: true``, else it exits with an error: in real time each node keeps its own
process, loop and priority. A recorder runs beside it in its own process, on the other core.
"""

from __future__ import annotations

from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.nodes.controller import ControllerNode
from piezo_control.ros.nodes.plant import PlantNode
from piezo_control.ros.nodes.reference_generator import ReferenceGeneratorNode


def main(args: list[str] | None = None) -> int:
    # The plant first: its lockstep loop drives the executor the other two answer on.
    return run_nodes((PlantNode, ControllerNode, ReferenceGeneratorNode), args,
                           executable="lockstep_loop")


if __name__ == "__main__":
    raise SystemExit(main())
