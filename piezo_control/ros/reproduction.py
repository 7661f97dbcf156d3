"""`piezo reproduce`'s cases through the real nodes: closed loops in lockstep sessions (side by
side, one ROS domain a lane) or in real time; open loops in the core (no controller node)."""

from __future__ import annotations

import os
import queue
import shutil
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

from piezo_control.analysis.simulation import Scenario
from piezo_control.experiments.reproduction import Failed, Job, run_offline
from piezo_control.ros.run import run_nodes
from piezo_control.ros.session import LockstepSession


class NodeRunner:
    """Closed-loop cases through the nodes; open loops in the core (no controller node).

    In lockstep, ``lanes`` LockstepSessions run cases side by side, lane i on ROS domain
    ROS_DOMAIN_ID + i (two lanes fill the two cores a single serial loop leaves half idle); each
    lane starts its nodes once and runs all its cases through them, with a new session only for
    a case that needs other fixed parameters. In real time, each case gets its own processes,
    one case at a time (timing is the point there). A lockstep case whose run is broken (a
    session that does not start, a service that does not answer, a recorder that missed
    samples) runs once more in a new session, which warms its links up again; if that fails
    too, it is yielded as Failed and the other cases go on.

    Parameters
    ----------
    lockstep : bool
        Lockstep sessions; False: real time.
    log_dir : Path
        Where the sessions and runs write their logs.
    lanes : int, optional
        Lockstep sessions side by side (one in real time).
    """

    def __init__(self, lockstep: bool, log_dir: Path, lanes: int = 2) -> None:
        self.lockstep = lockstep
        self.log_dir = log_dir
        self.lanes = lanes if lockstep else 1
        self.base_domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
        self.sessions: list[LockstepSession] = []  # every session started, for close()
        self.repeated: list[str] = []  # cases run again after a broken run, with the reason

    def record(self, jobs: list[Job]) -> Iterator[Job | Failed]:
        """Run the jobs: open loops offline, closed loops through the nodes.

        Parameters
        ----------
        jobs : list of Job
            (case, scenario, bag directory) of each.

        Yields
        ------
        Job or Failed
            Each job once its bag is written, or as Failed, in the order they finish.
        """
        closed = []
        for job in jobs:
            if job[0].controller == "open_loop":
                run_offline(*job)
                yield job
            else:
                closed.append(job)
        if not self.lockstep:
            for case, scene, bag in closed:
                try:
                    run_nodes(scene, bag, lockstep=False, log_dir=self.log_dir / case.name)
                    yield case, scene, bag
                except (RuntimeError, TimeoutError) as error:  # the nodes did not come up
                    yield Failed((case, scene, bag), str(error))
            return
        todo: queue.Queue[Job] = queue.Queue()
        for job in closed:
            todo.put(job)
        done: queue.Queue[Job | Failed | BaseException] = queue.Queue()
        lanes = [threading.Thread(target=self._lane, args=(i, todo, done), daemon=True)
                 for i in range(min(self.lanes, len(closed)))]
        for lane in lanes:
            lane.start()
        for _ in closed:
            finished = done.get()
            if isinstance(finished, BaseException):
                raise finished
            yield finished

    def _lane(self, index: int, todo: queue.Queue[Job],
              done: queue.Queue[Job | Failed | BaseException]) -> None:
        session: LockstepSession | None = None
        try:
            while True:
                try:
                    case, scene, bag = todo.get_nowait()
                except queue.Empty:
                    return
                for attempt in (1, 2):
                    if session is not None and not session.accepts(scene):
                        session.close()  # fixed parameters differ: a new session for this case
                        session = None
                    try:
                        if session is None:
                            session = self._session(index, scene)
                        session.record(scene, bag)
                        done.put((case, scene, bag))
                        break
                    except (RuntimeError, TimeoutError) as error:  # e.g. a starved recorder
                        again = attempt == 1
                        self.repeated.append(f"{case.name}: {error}")
                        print(f"\n{case.name}: {error}; "
                              + ("running it again in a new session" if again else "failed"),
                              file=sys.stderr, flush=True)
                        shutil.rmtree(bag, ignore_errors=True)
                        if session is not None:
                            session.close()
                            session = None
                        if not again:
                            done.put(Failed((case, scene, bag), str(error)))
        except BaseException as error:  # to the caller's thread, which raises it
            done.put(error)

    def _session(self, index: int, first: Scenario) -> LockstepSession:
        """A started session of lane ``index`` (its own ROS domain); RuntimeError if the nodes
        do not come up or their links do not warm up."""
        log = self.log_dir / f"lane_{index}_session_{len(self.sessions) + 1}"
        session = LockstepSession(first, log, (self.base_domain + index) % 233)
        self.sessions.append(session)
        return session.start()

    def describe(self) -> str:
        """How the cases ran: clock, lanes, sessions and broken runs with their reasons."""
        if not self.lockstep:
            return "nodes, realtime"
        return (f"nodes, lockstep, {self.lanes} lane(s), {len(self.sessions)} session(s) of"
                f" running nodes, {len(self.repeated)} broken run(s)"
                + "".join(f"; {reason}" for reason in self.repeated))

    def close(self) -> None:
        """Stop every session's nodes."""
        for session in self.sessions:
            session.close()
