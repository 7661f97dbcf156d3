"""Two axes at once in namespaces /x and /y: six processes, each axis on its own topics."""

from __future__ import annotations

import numpy as np
from ros_helpers import TopicLog, after_plant_stalls, start_axis, stop_all, wait_for_loop

# Different references, so crossed topics would show: x as the demo, y smaller, faster, offset.
REFERENCES = {
    "/x": {"amplitude": 50e-6, "offset": 0.0, "frequency": 1.0},
    "/y": {"amplitude": 20e-6, "offset": 10e-6, "frequency": 2.0},
}
# Six nodes on two cores: the references at 250 Hz (the controller holds the latest) to save
# CPU, PI which tolerates the commands that arrive samples late, and a loose bound (one axis
# alone: test_ros_loop). What this test is about is that each axis follows its own reference.
REFERENCE_RATE = 250.0  # [Hz]
RMS_BOUND = 0.4  # of the axis's amplitude


def test_two_namespaced_axes_track_their_own_reference(ros_env, ros_client, tmp_path) -> None:
    logs = {ns: TopicLog(ros_client, f"{ns}/controller_state") for ns in REFERENCES}
    processes = []
    try:
        for ns, ref in REFERENCES.items():
            extra = [arg for name, value in {**ref, "rate": REFERENCE_RATE}.items()
                     for arg in ("-p", f"{name}:={value!r}")]
            pi = ["-p", "mode:=pi", "-p", "feedforward:=none"]
            processes += start_axis(ns, ros_env, tmp_path, {"reference_generator": extra,
                                                            "controller": pi})
        for log in logs.values():
            wait_for_loop(ros_client, log, processes, tmp_path)
        for log in logs.values():
            log.take()
        ros_client.spin_for(3.0)
        for ns, log in logs.items():
            stamps, state = log.take()
            after_gap = after_plant_stalls(stamps)  # left out: the stage stood still
            keep = (stamps >= stamps[0] + 1.0) & ~after_gap
            ref = REFERENCES[ns]
            reference = state["reference"][keep]
            rms = float(np.sqrt(np.mean(state["error"][keep] ** 2)))
            print(f"\n{ns}: {stamps.size} samples ({np.sum(after_gap)} after plant stalls),"
                  f" reference {1e6 * reference.min():.1f}.."
                  f"{1e6 * reference.max():.1f} um, RMS error {1e6 * rms:.3f} um")
            assert np.isclose(reference.max(), ref["offset"] + ref["amplitude"], atol=2e-6)
            assert np.isclose(reference.min(), ref["offset"] - ref["amplitude"], atol=2e-6)
            assert rms < RMS_BOUND * ref["amplitude"]
            assert np.corrcoef(reference, state["displacement"][keep])[0, 1] > 0.9
    finally:
        codes = stop_all(processes)
        for log in logs.values():
            ros_client.node.destroy_subscription(log.subscription)
    assert codes == [0] * 6
