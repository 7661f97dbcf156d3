"""``LockstepSession``: the session's processes, started once and warmed up, and each run's
parameters set, its episode recorded and checked, its Run read from the bag.

Before the first run, warm-up episodes run until the recorder has received every topic: graph
counts run ahead of the matching of readers and writers, and a link that matched late would
cost the first run its first samples.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from types import TracebackType
from typing import Any

from piezo_control.analysis.simulation import Run, Scenario
from piezo_control.bags.runs import read_run
from piezo_control.control.config import CONTROLLER_PARAMS
from piezo_control.params import interface
from piezo_control.plant.load_schedule import load_at
from piezo_control.ros.lockstep import EpisodeSummary
from piezo_control.ros.processes import start_node, stop, write_params_file
from piezo_control.ros.session.episodes import PER_SAMPLE_TOPICS, EpisodeClient
from piezo_control.ros.session.parameters import (
    controller_parameters,
    node_parameters,
    plant_parameters,
    plant_run_parameters,
    reference_parameters,
)

STARTUP_TIMEOUT = 60.0  # [s] process start, imports and discovery on a loaded 2-core machine
WARMUP_DURATION = 0.02  # [s] of sim time per warm-up episode
WARMUP_ATTEMPTS = 50
RECORDER_TIMEOUT = 30.0  # [s] for the recorder to take a run's last messages
# The executables a session starts, in order (the recorder first: nothing is sent before it
# listens): the loop's three nodes and the recorder composed in one process, handing samples over
# in memory (nodes/loop.py, its record parameter), or each in its own as `ros2 run` starts them.
COMPOSED = ("lockstep_loop",)
SEPARATE = ("recorder", "controller", "reference_generator", "plant")


class LockstepSession:
    """``with LockstepSession(first, log_dir) as session: session.run(scenario, bag)``
    (or ``start()`` and ``close()``).

    Every scenario of a session shares what the nodes fix at start: the plant's preset and
    rate, the controller's read-only parameters (voltage limits, period); ``run`` raises
    ValueError for one that does not.

    Parameters
    ----------
    first : Scenario
        The first run: its parameters are the nodes' launch parameters.
    log_dir : Path, optional
        The nodes' logs and parameter file; None: a new temporary directory.
    domain_id : int, optional
        The nodes' ROS domain; None: this process's ROS_DOMAIN_ID.
    composed : bool, optional
        The plant, the controller, the reference generator and the recorder in one process
        (lockstep_loop); False: in four.
    """

    def __init__(self, first: Scenario, log_dir: Path | None = None,
                 domain_id: int | None = None, composed: bool = True) -> None:
        self.domain_id = domain_id  # None: this process's ROS_DOMAIN_ID
        self.executables = COMPOSED if composed else SEPARATE
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix="piezo_session_"))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.launch = node_parameters(first)
        self.controller = dict(self.launch["controller"])
        self.processes: list[Any] = []
        self.nodes = EpisodeClient(self.log_dir)
        self.warmup_episodes = 0  # the warm-up episodes start() ran, the last one complete

    @property
    def summary(self) -> EpisodeSummary | None:
        """The plant's summary of the last episode."""
        return self.nodes.summary

    def __enter__(self) -> LockstepSession:
        return self.start()

    def start(self) -> LockstepSession:
        """Start the session's processes and warm the links up; ``close()`` stops them.

        Returns
        -------
        LockstepSession
            This session, started.

        Raises
        ------
        RuntimeError
            The nodes did not come up, or the recorder missed samples in every warm-up.
        """
        params_file = write_params_file(self.log_dir / "session_parameters.yaml", self.launch)
        bag = self.nodes.bag
        shutil.rmtree(bag, ignore_errors=True)
        env = dict(os.environ)
        if self.domain_id is not None:
            env["ROS_DOMAIN_ID"] = str(self.domain_id)
        try:
            for index, name in enumerate(self.executables):
                # the recorder on sim time keeps every sample of the episode (docs/safety.md)
                args = (["-p", f"output:={bag}", "-p", "use_sim_time:=true"]
                        if name == "recorder" else ["--params-file", str(params_file)])
                if name in COMPOSED:
                    args += ["-p", f"record:={bag}"]
                self.processes.append(start_node(name, args, env,
                                                 log=self.log_dir / f"{index}_{name}.log"))
            self.nodes.connect(f"piezo_session_{os.getpid()}_{id(self)}", self.domain_id)
            self._warm_up()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        """Stop the processes (the plant first) and the client."""
        for process in reversed(self.processes):  # the plant first, the recorder last
            stop(process)
        self.processes.clear()
        self.nodes.close()

    def _warm_up(self) -> None:
        """Short episodes until one reaches the recorder on every topic from its sample 0."""
        if not self.nodes.wait_for_services(STARTUP_TIMEOUT):
            raise RuntimeError(f"nodes did not come up in {STARTUP_TIMEOUT} s; see {self.log_dir}")
        self.nodes.set_or_raise("/plant", {"lockstep_duration": WARMUP_DURATION})
        wanted = {f"/{topic}" for topic in interface.LOOP_TOPICS}
        for attempt in range(WARMUP_ATTEMPTS):
            bag = self.log_dir / f"warmup_{attempt}"
            shutil.rmtree(bag, ignore_errors=True)
            summary, counts = self.nodes.record(bag, STARTUP_TIMEOUT, recorder_timeout=1.0)
            shutil.rmtree(bag)
            self.warmup_episodes = attempt + 1
            if set(counts) >= wanted and all(counts[t] == summary.samples
                                             for t in PER_SAMPLE_TOPICS):
                return
        raise RuntimeError(f"the recorder missed samples in {WARMUP_ATTEMPTS} warm-up episodes;"
                           f" see {self.log_dir}")

    def fixed_differences(self, scenario: Scenario) -> list[str]:
        """The parameters fixed at start in which ``scenario`` differs from the session.

        Parameters
        ----------
        scenario : Scenario
            A run.

        Returns
        -------
        list of str
            Their names, sorted; empty: the session can run it.
        """
        controller = controller_parameters(scenario)
        plant = plant_parameters(scenario)
        return sorted([name for name, value in controller.items()
                       if CONTROLLER_PARAMS[name].read_only and value != self.controller[name]]
                      + [name for name in ("preset", "signal_chain", "sensor_noise", "rate")
                         if plant[name] != self.launch["plant"][name]])

    def accepts(self, scenario: Scenario) -> bool:
        """Whether the session can run ``scenario`` (no :meth:`fixed_differences`)."""
        return not self.fixed_differences(scenario)

    def run(self, scenario: Scenario, bag_dir: Path) -> Run:
        """:meth:`record` ``scenario``, then read its Run from the bag.

        Parameters
        ----------
        scenario : Scenario
            The run.
        bag_dir : Path
            Its bag.

        Returns
        -------
        Run
            The recorded run, ``load_force`` from the scenario's schedule.
        """
        self.record(scenario, bag_dir)
        run = read_run(bag_dir)
        run.load_force = load_at(scenario.load_steps, run.time) + 0.0 * run.time
        return run

    def record(self, scenario: Scenario, bag_dir: Path) -> EpisodeSummary:
        """Run ``scenario`` and record it in ``bag_dir``.

        Parameters
        ----------
        scenario : Scenario
            The run.
        bag_dir : Path
            Its bag.

        Returns
        -------
        EpisodeSummary
            The plant's summary of the episode.

        Raises
        ------
        ValueError
            A parameter fixed at start differs from the session's.
        RuntimeError
            The run is not the scenario: a lockstep timeout (later commands paired with the
            wrong samples) or samples missing from the bag.
        """
        fixed = self.fixed_differences(scenario)
        if fixed:
            raise ValueError(f"{', '.join(fixed)} differ from the session's: start a new one")
        controller = controller_parameters(scenario)
        changed = {name: value for name, value in controller.items()
                   if value != self.controller[name]}
        if changed:
            self.nodes.set_or_raise("/controller", changed, atomically=True)
            self.controller.update(changed)
        self.nodes.set_or_raise("/reference_generator", reference_parameters(scenario),
                                atomically=True)
        self.nodes.set_or_raise("/plant", plant_run_parameters(scenario))
        summary, counts = self.nodes.record(bag_dir, STARTUP_TIMEOUT + 100.0 * scenario.duration,
                                            RECORDER_TIMEOUT)
        missing = {t: summary.samples - counts.get(t, 0) for t in PER_SAMPLE_TOPICS
                   if counts.get(t, 0) != summary.samples}
        if summary.timeouts or summary.samples != scenario.samples or missing:
            raise RuntimeError(f"lockstep run broken: {summary}, of {scenario.samples} samples;"
                               f" per-sample messages missing from the bag: {missing or 'none'}")
        return summary
