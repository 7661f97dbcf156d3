"""A bag's file written by a thread of its own: the thread that records (in a composition, the
control loop's own) hands the bytes over and never waits on the disk."""

from __future__ import annotations

import os
import queue
import threading
from collections.abc import Callable
from functools import partial
from pathlib import Path

Job = Callable[[], object]


def replace_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically: a kill during the write leaves the file before,
    never half of it.

    Parameters
    ----------
    path : pathlib.Path
        The file replaced (``<name>.tmp`` beside it is written first).
    text : str
        Its new content.
    """
    temporary = path.with_name(path.name + ".tmp")
    temporary.write_text(text)
    os.replace(temporary, path)


class BackgroundFile:
    """A binary stream for McapFile: ``write`` queues the bytes (``tell`` counts them) and a
    worker thread writes them in order; ``replace`` queues an atomic rewrite of a side file
    after them. The bytes given must not change afterwards. A failure of the worker is raised
    by the next call; ``close`` waits for what is queued, then closes the file.

    Parameters
    ----------
    path : pathlib.Path
        The file written (created or truncated).
    """

    def __init__(self, path: Path) -> None:
        self._file = open(path, "wb")  # closed by close()
        self._position = 0
        self._jobs: queue.SimpleQueue[Job | threading.Event | None] = queue.SimpleQueue()
        self._error: Exception | None = None
        self._worker = threading.Thread(target=self._work, name=f"write {path.name}",
                                        daemon=True)
        self._worker.start()

    def write(self, data: bytes | bytearray) -> int:
        """Queue ``data`` (not to be changed afterwards); its length in bytes."""
        self._submit(partial(self._file.write, data))
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        """The bytes written so far, queued ones included."""
        return self._position

    def flush(self) -> None:
        """Hand what is written so far to the OS (after the writes before it)."""
        self._submit(self._file.flush)

    def replace(self, path: Path, text: str) -> None:
        """After the writes before it, replace ``path`` by ``text`` (replace_text).

        Parameters
        ----------
        path : pathlib.Path
            The side file, e.g. metadata.yaml.
        text : str
            Its new content.
        """
        self._submit(partial(replace_text, path, text))

    def wait(self) -> None:
        """Return once everything queued before is done."""
        done = threading.Event()
        self._raise_failure()
        self._jobs.put(done)
        done.wait()
        self._raise_failure()

    def close(self) -> None:
        """Wait for what is queued, close the file, raise the worker's failure if any."""
        if self._worker.is_alive():
            self._jobs.put(None)
            self._worker.join()
            self._file.close()
        self._raise_failure()

    def _submit(self, job: Job) -> None:
        self._raise_failure()
        self._jobs.put(job)

    def _raise_failure(self) -> None:
        if isinstance(self._error, OSError):
            raise OSError(f"writing {self._file.name} failed: {self._error}") from self._error
        if self._error is not None:
            raise self._error

    def _work(self) -> None:
        while (job := self._jobs.get()) is not None:
            if isinstance(job, threading.Event):
                job.set()
            elif self._error is None:  # after a failure the rest is dropped, not half written
                try:
                    job()
                except Exception as error:  # the caller's next call raises it
                    self._error = error
