"""Start the package's nodes as separate processes (the demo, the benchmarks and the tests)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path


def write_params_file(path: Path, values: Mapping[str, Mapping[str, object]]) -> Path:
    """A ``--params-file`` giving each node, by name and in any namespace, its parameters.

    Parameters
    ----------
    path : Path
        The file to write.
    values : mapping of str to mapping
        Each node's parameters by node name.

    Returns
    -------
    Path
        ``path``.
    """
    import yaml

    path.write_text(yaml.safe_dump({f"/**/{name}": {"ros__parameters": dict(node_values)}
                                    for name, node_values in values.items()}))
    return path


def node_command(executable: str, ros_args: Sequence[str] = ()) -> list[str]:
    """The command line of ``piezo run EXECUTABLE --ros-args ...`` with this interpreter.

    Parameters
    ----------
    executable : str
        The node's executable (plant, controller, ...).
    ros_args : sequence of str, optional
        What follows ``--ros-args``.

    Returns
    -------
    list of str
        The command.
    """
    command = [sys.executable, "-m", "piezo_control.cli", "run", executable]
    if ros_args:
        command += ["--ros-args", *ros_args]
    return command


def start_node(executable: str, ros_args: Sequence[str] = (), env: dict[str, str] | None = None,
               log: Path | None = None) -> subprocess.Popen:
    """The node's process.

    Parameters
    ----------
    executable : str
        The node's executable.
    ros_args : sequence of str, optional
        What follows ``--ros-args``.
    env : dict of str to str, optional
        Its environment; None: this process's.
    log : Path, optional
        The file its output goes to; None: discarded.

    Returns
    -------
    subprocess.Popen
        The process, its standard input closed.
    """
    command, env = node_command(executable, ros_args), env or dict(os.environ)
    if log is None:
        return subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
    with open(log, "w") as output:  # the child holds its own copy of the file descriptor
        return subprocess.Popen(command, env=env, stdout=output, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL)


def stop(process: subprocess.Popen, timeout: float = 10.0) -> int:
    """SIGINT, then SIGKILL if the node does not exit in time.

    Parameters
    ----------
    process : subprocess.Popen
        The node's process.
    timeout : float, optional
        [s] for it to exit after SIGINT.

    Returns
    -------
    int
        Its exit status.
    """
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()
    return process.returncode


@contextmanager
def running(nodes: Sequence[tuple[str, Sequence[str]]], env: dict[str, str] | None = None,
            log_dir: Path | None = None) -> Iterator[list[subprocess.Popen]]:
    """Run nodes for the duration of the block, then stop them all.

    Parameters
    ----------
    nodes : sequence of (str, sequence of str)
        (executable, ros_args) of each, started in order.
    env : dict of str to str, optional
        Their environment; None: this process's.
    log_dir : Path, optional
        Where each writes ``INDEX_EXECUTABLE.log``; None: output discarded.

    Yields
    ------
    list of subprocess.Popen
        The processes.
    """
    processes: list[subprocess.Popen] = []
    try:
        for index, (executable, ros_args) in enumerate(nodes):
            log = None if log_dir is None else log_dir / f"{index}_{executable}.log"
            processes.append(start_node(executable, ros_args, env, log))
        yield processes
    finally:
        for process in processes:
            stop(process)
