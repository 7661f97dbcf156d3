"""An open-loop bag's samples paired with the command the plant held after each (its next
sample's effort): a sample whose next one the bag lost gets no command, not the effort of the
sample after the gap; a gap the plant made itself (it skipped ticks, its stage took one step)
keeps the pairing."""

from __future__ import annotations

import math

import numpy as np

from piezo_control.bags.runs import PLANT_SKIP, read_run
from piezo_control.bags.writer import BagWriter

PERIOD_NS = 1_000_000
LOST = 20  # the sample the bag lost
SKIP_AFTER = 40  # the plant skipped the ticks after this sample
SKIPPED = PLANT_SKIP + 5  # [periods] its stamps jump by this
COUNT = 60


def write_bag(path, ticks: list[int], efforts: list[float]) -> None:
    """Displacement samples at ``ticks`` periods, each with its effort (the command the plant
    held over the step that ended at it), and no voltage_command beside the plant's word."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = store.types
    with BagWriter(path) as bag:
        bag.add_topic("/displacement", "sensor_msgs/msg/JointState")
        bag.add_topic("/voltage_command", "std_msgs/msg/Float64")
        for k, effort in zip(ticks, efforts):
            stamp = types["builtin_interfaces/msg/Time"](sec=0, nanosec=k * PERIOD_NS)
            sample = types["sensor_msgs/msg/JointState"](
                header=types["std_msgs/msg/Header"](stamp=stamp, frame_id="stage"),
                name=["stage"], position=np.array([1e-6 * k]), velocity=np.zeros(0),
                effort=np.array([effort]))
            ns = 10**9 + k * PERIOD_NS
            bag.write("/displacement", bytes(store.serialize_cdr(
                sample, "sensor_msgs/msg/JointState")), ns)
            bag.write("/voltage_command", bytes(store.serialize_cdr(
                types["std_msgs/msg/Float64"](data=0.0), "std_msgs/msg/Float64")), ns + 1000)


def test_a_sample_whose_next_one_the_bag_lost_gets_no_command(tmp_path):
    # The plant's steps, one a published sample: tick k (its stamp / T), the command held
    # over the step after it (10 k V, all different), and the effort of the sample ending it.
    ticks = [*range(SKIP_AFTER + 1), *range(SKIP_AFTER + SKIPPED, SKIP_AFTER + SKIPPED + COUNT
                                            - SKIP_AFTER - 1)]
    held = [10.0 * k for k in ticks]  # after each sample
    efforts = [0.0, *held[:-1]]  # each sample's: the command held over the step before it
    kept = [j for j, k in enumerate(ticks) if k != LOST]  # the bag lost sample LOST
    write_bag(tmp_path / "lost", [ticks[j] for j in kept], [efforts[j] for j in kept])
    run = read_run(tmp_path / "lost")
    stamps = [ticks[j] for j in kept]
    assert run.time.size == len(kept)
    before = stamps.index(LOST - 1)
    # its next sample lost: the effort after the gap is the step after LOST's, not its own
    assert math.isnan(run.command[before])
    assert math.isnan(run.command[-1])  # the last: held after it, not known
    others = [i for i in range(len(kept) - 1) if i != before]
    assert np.array_equal(run.command[others], [held[kept[i]] for i in others])
    # across the plant's own skip the effort is the command after the sample before it
    assert run.command[stamps.index(SKIP_AFTER)] == 10.0 * SKIP_AFTER


def test_the_gap_a_plant_skips_is_the_deadline_loops():
    from piezo_control.ros.executor import MAX_LAG

    assert PLANT_SKIP == MAX_LAG


def test_the_fits_take_a_record_with_a_lost_sample(tmp_path):
    """`piezo identify` and `piezo tune` fit such a record: the unknown command takes the next
    known one (commanded_samples), and the feedforward fits leave the samples around the
    stamps' gap out (steady_samples)."""
    from piezo_control.analysis.identify import commanded_samples, steady_samples

    ticks = [k for k in range(COUNT) if k != LOST]
    write_bag(tmp_path / "lost", ticks, [10.0 * (k - 1) if k else 0.0 for k in ticks])
    run = read_run(tmp_path / "lost")
    samples = commanded_samples(run.command)
    assert samples.keep == slice(0, run.time.size - 1) and samples.filled == 1
    before = ticks.index(LOST - 1)
    assert samples.command[before] == samples.command[before + 1] == 10.0 * (LOST + 1)
    assert np.all(np.isfinite(samples.command))
    steady = steady_samples(run.time[samples.keep], samples.command, 5)
    assert not steady[before] and not steady[before + 1] and steady[:before - 5].all()
