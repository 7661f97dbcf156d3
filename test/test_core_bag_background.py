"""BackgroundFile: a bag's bytes written by a thread of their own, in order, without the caller
waiting on the disk; a failure of that thread raised to the caller, never lost."""

import threading

import pytest

from piezo_control.bags.background_file import BackgroundFile

WAIT = 10.0  # [s] only bounds a broken run: the events below are set at once when it works


def test_bytes_reach_the_file_in_order_and_tell_counts_them(tmp_path):
    stream = BackgroundFile(tmp_path / "f")
    chunk = bytearray(b"abc")
    stream.write(chunk)
    stream.write(b"def")
    assert stream.tell() == 6
    stream.close()
    assert (tmp_path / "f").read_bytes() == b"abcdef"


def test_a_write_returns_while_the_thread_is_still_busy(tmp_path):
    stream = BackgroundFile(tmp_path / "f")
    busy, release = threading.Event(), threading.Event()

    def slow_text() -> str:  # the thread's job holds the thread until released
        busy.set()
        assert release.wait(WAIT)
        return "side file"

    stream.replace(tmp_path / "side", slow_text)
    assert busy.wait(WAIT)
    stream.write(b"queued behind it")  # would deadlock if the caller wrote itself
    stream.flush()
    assert stream.tell() == 16
    assert (tmp_path / "f").read_bytes() == b""
    release.set()
    stream.wait()
    assert (tmp_path / "f").read_bytes() == b"queued behind it"
    assert (tmp_path / "side").read_text() == "side file"
    stream.close()


def test_a_failure_of_the_thread_is_raised_by_the_next_call_and_stops_the_writes(tmp_path):
    stream = BackgroundFile(tmp_path / "f")
    stream.write(b"before")
    stream.replace(tmp_path / "missing" / "side", lambda: "x")  # its directory does not exist
    stream.write(b"after")
    with pytest.raises(OSError, match="writing .*f failed"):
        stream.wait()
    with pytest.raises(OSError):
        stream.write(b"more")
    with pytest.raises(OSError):
        stream.close()
    assert (tmp_path / "f").read_bytes() == b"before"
