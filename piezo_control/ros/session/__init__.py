"""Lockstep runs through one set of running nodes: plant, controller, reference generator and
recorder start once, then run Scenario after Scenario, each recorded in its own bag.

Per run, through the nodes' standard services (what ``ros2 param set`` and ``ros2 service call``
do): the controller takes the run's parameters, the reference generator the waveform, the plant
``seed``, ``load_schedule`` and ``lockstep_duration``; then one episode is recorded in the run's
bag. Each run equals ``simulation.simulate(scenario)``; two runs of one scenario record the same
messages.

- :mod:`.parameters`: a Scenario as the nodes' parameters;
- :mod:`.episodes`: one episode through the services (:class:`EpisodeClient`);
- :mod:`.lockstep_session`: :class:`LockstepSession`, the processes and the runs.
"""

from piezo_control.ros.session.episodes import parse_counts
from piezo_control.ros.session.lockstep_session import LockstepSession
from piezo_control.ros.session.parameters import (
    controller_parameters,
    node_parameters,
    plant_parameters,
    plant_run_parameters,
    reference_parameters,
    typed,
)

__all__ = [
    "LockstepSession", "controller_parameters", "node_parameters", "parse_counts",
    "plant_parameters", "plant_run_parameters", "reference_parameters", "typed",
]
