"""One lockstep episode after another through the running nodes' standard services: the
recorder goes on in the episode's bag (its ``output``), the controller is reset, the plant runs
one episode from sim time 0 (``~/run_episode``, see piezo_control.ros.lockstep) and publishes its
summary, the recorder counts what it took; between two episodes it writes an idle bag.
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.srv import SetParametersAtomically
from std_srvs.srv import Trigger

from piezo_control.params import interface
from piezo_control.ros.client import RosClient
from piezo_control.ros.lockstep import LATCHED, EpisodeSummary

IDLE_BAG = "between_runs_"
RECORDER_POLL = 0.01  # [s] between two questions to the recorder (each costs it CPU)
RECORDER_IDLE = 2.0  # [s] without a new message: the missing ones are lost
# Written by the plant for every sample, hence one message per sample in a complete bag.
PER_SAMPLE_TOPICS = tuple(f"/{topic}" for topic in interface.PER_SAMPLE_TOPICS)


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


class EpisodeClient:
    """A client of the running nodes that records one episode after another: ``connect``, then
    ``record(bag, ...)`` per episode; ``close``.

    Parameters
    ----------
    log_dir : Path
        Where the idle bags go.

    Attributes
    ----------
    bag : Path
        What the recorder writes now: before ``connect``, the idle bag to launch it with.
    summary : EpisodeSummary or None
        The plant's summary of its last episode.
    """

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.ros: RosClient | None = None
        self.summary: EpisodeSummary | None = None
        self.episodes = 0
        self.bag = self._idle_bag()

    def connect(self, name: str, domain_id: int | None) -> None:
        """A client node ``name`` on ROS domain ``domain_id`` (None: this process's), listening
        to the plant's episode summaries."""
        self.ros = RosClient(name, domain_id)
        self.ros.node.create_subscription(DiagnosticStatus, "/plant/lockstep_episode",
                                          self._on_episode, LATCHED)

    def close(self) -> None:
        """Close the client; remove the idle bag (its recorder is stopped first)."""
        if self.ros is not None:
            self.ros.close()
            self.ros = None
        if self.bag.name.startswith(IDLE_BAG):
            shutil.rmtree(self.bag, ignore_errors=True)

    def _on_episode(self, status: DiagnosticStatus) -> None:
        self.summary = EpisodeSummary.from_status(status)

    def wait_for_services(self, timeout: float) -> bool:
        """Whether every service an episode calls came up within ``timeout`` [s]."""
        assert self.ros is not None
        return self.ros.spin_until(self._services_ready, timeout)

    def _services_ready(self) -> bool:
        assert self.ros is not None
        return all(self.ros.service_ready(kind, service) for kind, service in (
            (Trigger, "/plant/run_episode"), (Trigger, "/controller/reset"),
            (Trigger, "/recorder/message_counts"),
            (SetParametersAtomically, "/reference_generator/set_parameters_atomically")))

    def set_or_raise(self, node: str, values: Mapping[str, Any], atomically: bool = False) -> None:
        """Set parameters of ``node`` (see :meth:`RosClient.set_or_raise`)."""
        assert self.ros is not None
        self.ros.set_or_raise(node, values, atomically=atomically)

    def record(self, bag: Path, timeout: float,
               recorder_timeout: float) -> tuple[EpisodeSummary, dict[str, int]]:
        """One episode recorded in ``bag``.

        Parameters
        ----------
        bag : Path
            Its bag.
        timeout : float
            For the episode's summary [s].
        recorder_timeout : float
            For the recorder to take its last messages [s].

        Returns
        -------
        summary : EpisodeSummary
            The plant's.
        counts : dict of str to int
            The recorder's, by topic.

        Raises
        ------
        RuntimeError
            The episode did not end within ``timeout``.
        """
        self._record_to(bag)
        summary = self._episode(timeout)
        counts = self._recorded(summary.samples, recorder_timeout)
        self._record_to(self._idle_bag())
        return summary, counts

    def _episode(self, timeout: float) -> EpisodeSummary:
        """Reset the controller (its last stamps are the previous episode's), run one plant
        episode and wait for its summary."""
        assert self.ros is not None
        self.ros.trigger("/controller/reset")
        self.episodes += 1
        try:  # not sent twice: a second request would be refused while the first one runs
            self.ros.trigger("/plant/run_episode", attempts=1)
        except TimeoutError:  # the reply may be what was lost: the episode's summary decides
            pass
        if not self.ros.spin_until(
                lambda: self.summary is not None and self.summary.episode == self.episodes,
                timeout):
            raise RuntimeError(f"lockstep episode {self.episodes} did not end in {timeout} s;"
                               f" see {self.log_dir}")
        assert self.summary is not None
        return self.summary

    def _recorded(self, samples: int, timeout: float) -> dict[str, int]:
        """The recorder's counts once it has every sample's messages, once they have stopped
        growing for RECORDER_IDLE (lost messages never come), or at ``timeout``."""
        assert self.ros is not None
        deadline = time.monotonic() + timeout
        last: dict[str, int] = {}
        grew = time.monotonic()
        while True:
            counts = parse_counts(self.ros.trigger("/recorder/message_counts"))
            now = time.monotonic()
            if counts != last:
                last, grew = counts, now
            if (all(counts.get(t, 0) >= samples for t in PER_SAMPLE_TOPICS)
                    or now - grew > RECORDER_IDLE or now > deadline):
                return counts
            self.ros.spin_once(RECORDER_POLL)

    def _idle_bag(self) -> Path:
        """Where the recorder writes between two runs: nothing should come, and it goes."""
        bag = self.log_dir / f"{IDLE_BAG}{self.episodes}"
        shutil.rmtree(bag, ignore_errors=True)
        return bag

    def _record_to(self, bag: Path) -> None:
        """The recorder closes its bag and goes on in ``bag``; a closed idle bag is removed."""
        assert self.ros is not None
        self.ros.set_or_raise("/recorder", {"output": str(bag)})
        if self.bag.name.startswith(IDLE_BAG):
            shutil.rmtree(self.bag)
        self.bag = bag
