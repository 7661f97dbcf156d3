"""BackgroundFile: a bag's bytes written by a thread of their own, in order, without the caller
waiting on the disk; a failure of that thread raised to the caller, never lost."""

import os

import pytest

from piezo_control.bags.background_file import BackgroundFile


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
    # The side file's temporary is a FIFO: the thread's write to it blocks until it is read.
    os.mkfifo(tmp_path / "side.tmp")
    stream.replace(tmp_path / "side", "side file")
    stream.write(b"queued behind it")  # would block here if the caller wrote itself
    stream.flush()
    assert stream.tell() == 16
    assert (tmp_path / "f").read_bytes() == b""
    assert (tmp_path / "side.tmp").read_text() == "side file"  # releases the thread
    stream.wait()
    assert (tmp_path / "f").read_bytes() == b"queued behind it"
    stream.close()


def test_a_failure_of_the_thread_is_raised_by_the_next_call_and_stops_the_writes(tmp_path):
    stream = BackgroundFile(tmp_path / "f")
    stream.write(b"before")
    stream.replace(tmp_path / "missing" / "side", "x")  # its directory does not exist
    stream.write(b"after")
    with pytest.raises(OSError, match="writing .*f failed"):
        stream.wait()
    with pytest.raises(OSError):
        stream.write(b"more")
    with pytest.raises(OSError):
        stream.close()
    assert (tmp_path / "f").read_bytes() == b"before"
