"""Lockstep runs through one set of running nodes: plant, controller, reference generator and
recorder start once, then run Scenario after Scenario, each recorded in its own bag.

Per run, through the nodes' standard services (what ``ros2 param set`` and ``ros2 service call``
do): the recorder goes on in the run's bag (its ``output``), the controller takes the run's
parameters and is reset, the reference generator takes the waveform, the plant takes ``seed``,
``load_schedule`` and ``lockstep_duration`` and runs one episode from sim time 0
(``~/run_episode``, see piezo_control.ros.lockstep). Each run equals
``simulation.simulate(scenario)``; two runs of one scenario record the same messages.

Before the first run, warm-up episodes run until the recorder has received every topic: graph
counts run ahead of the matching of readers and writers, and a link that matched late would
cost the first run its first samples.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.srv import SetParametersAtomically
from std_srvs.srv import Trigger

from piezo_control.analysis.simulation import Run, Scenario
from piezo_control.bags.runs import read_run
from piezo_control.control.config import CONTROLLER_PARAMS
from piezo_control.params import interface
from piezo_control.params.spec import ParamSpec
from piezo_control.plant.config import PlantConfig
from piezo_control.plant.load_schedule import format_load_schedule, load_at
from piezo_control.ros.client import RosClient
from piezo_control.ros.lockstep import LATCHED, EpisodeSummary
from piezo_control.ros.processes import start_node, stop, write_params_file

STARTUP_TIMEOUT = 60.0  # [s] process start, imports and discovery on a loaded 2-core machine
WARMUP_DURATION = 0.02  # [s] of sim time per warm-up episode
WARMUP_ATTEMPTS = 50
IDLE_BAG = "between_runs_"
RECORDER_TIMEOUT = 30.0  # [s] for the recorder to take a run's last messages
RECORDER_POLL = 0.01  # [s] between two questions to the recorder (each costs it CPU)
RECORDER_IDLE = 2.0  # [s] without a new message: the missing ones are lost
# The executables a session starts, in order (the recorder first: nothing is sent before it
# listens): the loop's three nodes and the recorder composed in one process, handing samples over
# in memory (nodes/loop.py, its record parameter), or each in its own as `ros2 run` starts them.
COMPOSED = ("lockstep_loop",)
SEPARATE = ("recorder", "controller", "reference_generator", "plant")
# Written by the plant for every sample, hence one message per sample in a complete bag.
PER_SAMPLE_TOPICS = tuple(f"/{topic}" for topic in interface.PER_SAMPLE_TOPICS)


def plant_parameters(scenario: Scenario) -> dict[str, Any]:
    """The plant parameters that rebuild ``scenario``'s plant.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        The plant's parameters by name, with rate and those of :func:`plant_run_parameters`.

    Raises
    ------
    ValueError
        The scenario's preset is changed in ways no plant parameter expresses.
    """
    preset = scenario.preset
    sensor = preset.chain.sensor
    values: dict[str, Any] = {"preset": preset.name, "signal_chain": sensor is not None,
                              "sensor_noise": sensor.noise_std if sensor is not None else 0.0}
    if PlantConfig.of(values).model() != preset:
        raise ValueError(f"preset {preset.name!r} is changed in ways plant parameters cannot"
                         " express (only signal_chain and sensor_noise)")
    return {**values, "rate": 1.0 / scenario.period, **plant_run_parameters(scenario)}


def plant_run_parameters(scenario: Scenario) -> dict[str, Any]:
    """What may change between two runs of one plant process.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        seed, load_schedule and lockstep_duration.
    """
    return {"seed": scenario.seed,
            "load_schedule": format_load_schedule(scenario.load_steps),
            "lockstep_duration": scenario.duration}


def reference_parameters(scenario: Scenario) -> dict[str, Any]:
    """The reference generator's waveform parameters of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        waveform, amplitude, offset, frequency and edge_time.
    """
    wave = scenario.waveform
    return {"waveform": wave.kind, "amplitude": wave.amplitude, "offset": wave.offset,
            "frequency": wave.frequency, "edge_time": wave.edge_time}


def controller_parameters(scenario: Scenario) -> dict[str, Any]:
    """Every controller parameter of ``scenario``: its own values over the defaults, typed.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        Each controller parameter by name, as its declared type.

    Raises
    ------
    ValueError
        The scenario has no controller (an open loop).
    """
    if scenario.controller is None:
        raise ValueError("nodes run closed loops: the scenario needs a controller")
    values = {name: spec.default for name, spec in CONTROLLER_PARAMS.items()}
    values.update(scenario.controller, period=scenario.period)
    return {name: typed(CONTROLLER_PARAMS[name], value) for name, value in values.items()}


def typed(spec: ParamSpec, value: Any) -> Any:
    """``value`` as the parameter's declared type (a service refuses 100 for a double).

    Parameters
    ----------
    spec : ParamSpec
        The parameter.
    value : object
        A value of it.

    Returns
    -------
    object
        A float for an int given to a float parameter, else ``value``.
    """
    return float(value) if spec.kind is float and isinstance(value, int) else value


def node_parameters(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """The launch parameters of a lockstep session whose first run is ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to dict
        Each node's parameters by node name.
    """
    sim_time = {"use_sim_time": True}
    return {
        "plant": {**plant_parameters(scenario), "clock_mode": "lockstep",
                  "lockstep_start": "on_request",
                  "lockstep_subscribers": 2},  # the controller and the recorder
        "controller": {**controller_parameters(scenario), **sim_time},
        "reference_generator": {**reference_parameters(scenario),
                                "rate": 1.0 / scenario.period, **sim_time},
    }


def parse_counts(text: str) -> dict[str, int]:
    """The recorder's ``~/message_counts`` answer.

    Parameters
    ----------
    text : str
        'TOPIC: COUNT' lines.

    Returns
    -------
    dict of str to int
        Each topic's count.
    """
    return {topic: int(count) for topic, count in
            (line.rsplit(": ", 1) for line in text.splitlines() if line)}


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
        self.client: RosClient | None = None
        self.summary: EpisodeSummary | None = None
        self.episodes = 0
        self.bag = self._idle_bag()  # what the recorder writes now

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
        shutil.rmtree(self.bag, ignore_errors=True)
        env = dict(os.environ)
        if self.domain_id is not None:
            env["ROS_DOMAIN_ID"] = str(self.domain_id)
        try:
            for index, name in enumerate(self.executables):
                args = (["-p", f"output:={self.bag}"] if name == "recorder"
                        else ["--params-file", str(params_file)])
                if name in COMPOSED:
                    args += ["-p", f"record:={self.bag}"]
                self.processes.append(start_node(name, args, env,
                                                 log=self.log_dir / f"{index}_{name}.log"))
            self.client = RosClient(f"piezo_session_{os.getpid()}_{id(self)}", self.domain_id)
            self.client.node.create_subscription(DiagnosticStatus, "/plant/lockstep_episode",
                                                 self._on_episode, LATCHED)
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
        if self.client is not None:
            self.client.close()
            self.client = None
        if self.bag.name.startswith(IDLE_BAG):
            shutil.rmtree(self.bag, ignore_errors=True)

    def _on_episode(self, status: DiagnosticStatus) -> None:
        self.summary = EpisodeSummary.from_status(status)

    def _warm_up(self) -> None:
        """Short episodes until one reaches the recorder on every topic from its sample 0."""
        assert self.client is not None
        if not self.client.spin_until(self._services_ready, STARTUP_TIMEOUT):
            raise RuntimeError(f"nodes did not come up in {STARTUP_TIMEOUT} s; see {self.log_dir}")
        self.client.set_or_raise("/plant", {"lockstep_duration": WARMUP_DURATION})
        wanted = {f"/{topic}" for topic in interface.LOOP_TOPICS}
        for attempt in range(WARMUP_ATTEMPTS):
            bag = self.log_dir / f"warmup_{attempt}"
            shutil.rmtree(bag, ignore_errors=True)
            self._record_to(bag)
            summary = self._episode(STARTUP_TIMEOUT)
            counts = self._recorded(summary.samples, timeout=1.0)
            self._close_bag()
            shutil.rmtree(bag)
            if set(counts) >= wanted and all(counts[t] == summary.samples
                                             for t in PER_SAMPLE_TOPICS):
                return
        raise RuntimeError(f"the recorder missed samples in {WARMUP_ATTEMPTS} warm-up episodes;"
                           f" see {self.log_dir}")

    def _services_ready(self) -> bool:
        assert self.client is not None
        return all(self.client.service_ready(kind, service) for kind, service in (
            (Trigger, "/plant/run_episode"), (Trigger, "/controller/reset"),
            (Trigger, "/recorder/message_counts"),
            (SetParametersAtomically, "/reference_generator/set_parameters_atomically")))

    def _episode(self, timeout: float) -> EpisodeSummary:
        """Reset the controller (its last stamps are the previous episode's), run one plant
        episode and wait for its summary."""
        assert self.client is not None
        self.client.trigger("/controller/reset")
        self.episodes += 1
        try:  # not sent twice: a second request would be refused while the first one runs
            self.client.trigger("/plant/run_episode", attempts=1)
        except TimeoutError:  # the reply may be what was lost: the episode's summary decides
            pass
        if not self.client.spin_until(
                lambda: self.summary is not None and self.summary.episode == self.episodes,
                timeout):
            raise RuntimeError(f"lockstep episode {self.episodes} did not end in {timeout} s;"
                               f" see {self.log_dir}")
        assert self.summary is not None
        return self.summary

    def _recorded(self, samples: int, timeout: float) -> dict[str, int]:
        """The recorder's counts once it has every sample's messages, once they have stopped
        growing for RECORDER_IDLE (lost messages never come), or at ``timeout``."""
        assert self.client is not None
        deadline = time.monotonic() + timeout
        last: dict[str, int] = {}
        grew = time.monotonic()
        while True:
            counts = parse_counts(self.client.trigger("/recorder/message_counts"))
            now = time.monotonic()
            if counts != last:
                last, grew = counts, now
            if (all(counts.get(t, 0) >= samples for t in PER_SAMPLE_TOPICS)
                    or now - grew > RECORDER_IDLE or now > deadline):
                return counts
            self.client.spin_once(RECORDER_POLL)

    def _idle_bag(self) -> Path:
        """Where the recorder writes between two runs: nothing should come, and it goes."""
        bag = self.log_dir / f"{IDLE_BAG}{self.episodes}"
        shutil.rmtree(bag, ignore_errors=True)
        return bag

    def _record_to(self, bag: Path) -> None:
        """The recorder closes its bag and goes on in ``bag``; a closed idle bag is removed."""
        assert self.client is not None
        self.client.set_or_raise("/recorder", {"output": str(bag)})
        if self.bag.name.startswith(IDLE_BAG):
            shutil.rmtree(self.bag)
        self.bag = bag

    def _close_bag(self) -> None:
        self._record_to(self._idle_bag())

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
        assert self.client is not None
        fixed = self.fixed_differences(scenario)
        if fixed:
            raise ValueError(f"{', '.join(fixed)} differ from the session's: start a new one")
        controller = controller_parameters(scenario)
        changed = {name: value for name, value in controller.items()
                   if value != self.controller[name]}
        if changed:
            self.client.set_or_raise("/controller", changed, atomically=True)
            self.controller.update(changed)
        self.client.set_or_raise("/reference_generator", reference_parameters(scenario),
                                 atomically=True)
        self.client.set_or_raise("/plant", plant_run_parameters(scenario))
        self._record_to(bag_dir)
        summary = self._episode(STARTUP_TIMEOUT + 100.0 * scenario.duration)
        counts = self._recorded(summary.samples, RECORDER_TIMEOUT)
        self._close_bag()
        missing = {t: summary.samples - counts.get(t, 0) for t in PER_SAMPLE_TOPICS
                   if counts.get(t, 0) != summary.samples}
        if summary.timeouts or summary.samples != scenario.samples or missing:
            raise RuntimeError(f"lockstep run broken: {summary}, of {scenario.samples} samples;"
                               f" per-sample messages missing from the bag: {missing or 'none'}")
        return summary
