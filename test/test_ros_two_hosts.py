"""Plant and controller on two hosts: two network namespaces joined by a veth pair, the plant (and
a recorder of what it sees) in one, reference generator, controller and recorder in the other,
discovery across the link by ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET and again by ROS_STATIC_PEERS
with multicast unrouted. The link is cut (``ip link set ... down``) for 0.5 s and for 5 s, and
flapped (down 20 ms every 200 ms for 10 s); both recorders' bags are read afterwards.

Needs root (network namespaces): skipped, saying so, without it. Each run makes its own
namespaces and veth names and removes them at the end, failed or not.

What is asserted is what the nodes decide: each watchdog went to 0 V within its timeout and
said so on /diagnostics, counted the trip, nothing crashed, the bags have the cut's gap and no
other loss. Tracking is bounded by ratios to the same run's figure before the cut, by the
median error (the shared 2-core machine stalls the plant now and then).
"""

from __future__ import annotations

import os
import random
import shutil
import subprocess
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest
from ros_helpers import ROOT

from piezo_control.bags import cdr
from piezo_control.bags.reader import read_bag
from piezo_control.ros.executor import MAX_LAG
from piezo_control.ros.processes import node_command, stop

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(os.geteuid() != 0 or shutil.which("ip") is None,
                       reason="two hosts need network namespaces: root and iproute2's ip"),
]

PERIOD = 1e-3  # [s] the plant's sample period
TIMEOUT = 0.1  # [s] displacement_timeout and command_timeout (the defaults)
WATCHDOG_CHECK = 0.01  # [s] the controller's watchdog timer
LATE = 0.3  # [s] on top of a timeout: a process of this shared machine waiting for a CPU
STARTUP = 40.0  # [s] four processes' start and discovery across the link, on a loaded machine
SETTLE = 5.0  # [s] of the closed loop before the first measure: the learning's first periods
BEFORE = 2.0  # [s] the tracking figure before a cut: two periods of the 1 Hz sine
AFTER = (1.0, 3.0)  # [s] after the link returns: the window tracking is held to
# A median |error| below 3 um: what the one-host loop test bounds the RMS error of the adaptive
# law alone by (test_ros_loop); the demo's controller adds feedforward and learning (0.03 um
# RMS on a quiet machine).
ONE_HOST_ERROR = 3e-6  # [m]
FLAP = (0.02, 0.2, 10.0)  # [s] down, every, for
ARP_RETRY_MS = 10  # the veth ends' address resolution asked again after this (Link.create)
RECORDED = ["/displacement", "/reference", "/voltage_command", "/controller_state",
               "/diagnostics"]


def ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=10)


@dataclass
class Link:
    """Two namespaces ``a`` (the plant's host) and ``b`` (the controller's) and the veth pair
    between them, its ends ``a_end`` in a and ``b_end`` in b with addresses on one /24."""

    tag: str = field(default_factory=lambda: f"{os.getpid() % 100000:05d}"
                     f"{random.randrange(1000):03d}")
    subnet: str = field(default_factory=lambda: f"10.{random.randrange(200, 250)}"
                        f".{random.randrange(256)}")

    def __post_init__(self) -> None:
        self.a, self.b = f"piezo_a_{self.tag}", f"piezo_b_{self.tag}"
        self.a_end, self.b_end = f"pza{self.tag}", f"pzb{self.tag}"  # 11 of IFNAMSIZ's 15
        self.addresses = (f"{self.subnet}.1", f"{self.subnet}.2")
        self.multicast = True

    def create(self) -> None:
        ip("netns", "add", self.a)
        ip("netns", "add", self.b)
        ip("link", "add", self.a_end, "netns", self.a, "type", "veth", "peer", "name", self.b_end,
           "netns", self.b)
        for ns, end, address in ((self.a, self.a_end, self.addresses[0]),
                                 (self.b, self.b_end, self.addresses[1])):
            ip("-n", ns, "link", "set", "lo", "up")
            ip("-n", ns, "addr", "add", f"{address}/24", "dev", end)
            # An end that comes up asks for its peer's address at once; where that request or
            # its reply is lost as the ends come up (3 of 250 flaps here), the kernel asks again
            # only after retrans_time_ms, 1 s by default: one direction of the link carries
            # nothing until then, or until the next flap, and both watchdogs trip.
            ip("-n", ns, "ntable", "change", "name", "arp_cache", "dev", end, "retrans",
               str(ARP_RETRY_MS))  # net.ipv4.neigh.<end>.retrans_time_ms
            ip("-n", ns, "link", "set", end, "up")
        self.route_multicast(True)

    def route_multicast(self, on: bool) -> None:
        """Multicast (SUBNET discovery) routed over the link, or not (static peers only)."""
        self.multicast = on
        for ns, end in ((self.a, self.a_end), (self.b, self.b_end)):
            if on:
                ip("-n", ns, "route", "replace", "224.0.0.0/4", "dev", end)
            else:
                subprocess.run(["ip", "-n", ns, "route", "del", "224.0.0.0/4"],
                               capture_output=True, timeout=10)

    def down(self) -> float:
        """The link cut (the plant's end down, so both lose carrier); the wall time of the cut."""
        ip("-n", self.a, "link", "set", self.a_end, "down")
        return time.time()

    def up(self) -> float:
        """The link back; the wall time its ``ip`` command began: the link was down until then,
        and carries some milliseconds later (on a loaded machine the command's return comes
        later still, after the nodes have talked again). A downed end loses its routes: the
        multicast route comes back with it."""
        restoring = time.time()
        ip("-n", self.a, "link", "set", self.a_end, "up")
        if self.multicast:
            self.route_multicast(True)
        return restoring

    def remove(self) -> None:
        """Both namespaces; the veth pair and addresses go with them."""
        for ns in (self.a, self.b):
            subprocess.run(["ip", "netns", "delete", ns], capture_output=True, timeout=10)


@pytest.fixture(scope="module")
def link() -> Iterator[Link]:
    made = Link()
    try:
        made.create()
        yield made
    finally:
        made.remove()


@dataclass
class Hosts:
    """The four node processes and two recorders of one discovery mode."""

    link: Link
    env: dict[str, str]
    log_dir: Path
    processes: dict[str, subprocess.Popen] = field(default_factory=dict)

    def start(self, name: str, ns: str, executable: str, ros_args: Sequence[str]) -> None:
        command = ["ip", "netns", "exec", ns, *node_command(executable, ros_args)]
        with open(self.log_dir / f"{name}.log", "w") as log:
            self.processes[name] = subprocess.Popen(command, env=self.env, stdout=log,
                                                    stderr=subprocess.STDOUT,
                                                    stdin=subprocess.DEVNULL)

    def stop(self) -> dict[str, int]:
        return {name: stop(process) for name, process in self.processes.items()}

    def crashed(self) -> list[str]:
        return [name for name, p in self.processes.items() if p.poll() is not None]


def run_hosts(link: Link, env: dict[str, str], log_dir: Path, script) -> dict[str, object]:
    """Start the two hosts' nodes in ``link``'s namespaces, wait until the controller's side
    records controller_state, run ``script(hosts)`` (it cuts the link and returns its times),
    stop every node, and read both bags. Fails on a node that exited on its own or an exit code
    other than SIGINT's 0 or the stop's SIGKILL."""
    params = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
    hosts = Hosts(link, env, log_dir)
    bags = {"plant": log_dir / "bag_plant", "controller": log_dir / "bag_controller"}
    topics = "topics:=[" + ",".join(RECORDED) + "]"
    try:
        hosts.start("plant", link.a, "plant", params)
        hosts.start("recorder_plant", link.a, "recorder",
                    ["-r", "__node:=recorder_plant", "-p", f"output:={bags['plant']}",
                     "-p", topics])
        hosts.start("reference_generator", link.b, "reference_generator", params)
        hosts.start("controller", link.b, "controller", params)
        hosts.start("recorder", link.b, "recorder",
                    ["-p", f"output:={bags['controller']}", "-p", topics])
        started = time.monotonic()
        # the controller's side has its bag's first chunk once the loop runs across the link
        while not any(bags["controller"].glob("*.mcap")) or not closed_loop(hosts):
            assert not hosts.crashed(), f"exited: {hosts.crashed()}\n{logs(log_dir)}"
            assert time.monotonic() - started < STARTUP, (
                f"loop not closed across the link after {STARTUP} s\n{logs(log_dir)}")
            time.sleep(0.2)
        time.sleep(SETTLE)
        times = script(hosts)
        assert not hosts.crashed(), f"exited during the run: {hosts.crashed()}\n{logs(log_dir)}"
    finally:
        codes = hosts.stop()
    assert set(codes.values()) <= {0, -9}, f"nodes crashed: {codes}\n{logs(log_dir)}"
    return {"times": times, "plant": read(bags["plant"]), "controller": read(bags["controller"])}


def closed_loop(hosts: Hosts) -> bool:
    """Whether the plant steps (it starts once a command comes): its log says so."""
    text = (hosts.log_dir / "controller.log").read_text()
    return "voltage_command has a subscriber" in text


def logs(log_dir: Path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text()[-3000:]}"
                     for p in sorted(log_dir.glob("*.log")))


@dataclass
class Bag:
    """What a recorder wrote: JointState topics as (stamps [s], log times [s], {name: values}),
    voltage_command as (log times [s], values), /diagnostics as (log time [s], status)."""

    joints: dict[str, tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]]
    commands: tuple[np.ndarray, np.ndarray]
    diagnostics: list[tuple[float, object]]

    def status(self, node: str) -> list[tuple[float, object]]:
        return [(t, s) for t, s in self.diagnostics if s.name == node]


def read(path: Path) -> Bag:
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.serialization import deserialize_message

    rows: dict[str, list] = {"/displacement": [], "/controller_state": []}
    names: dict[str, list[str]] = {}
    commands, diagnostics = [], []
    for topic, _, log_ns, data in read_bag(path):
        if topic in rows:  # the plant's samples carry in effort the command they held
            cursor = cdr.Cursor(data)
            stamp_ns = cursor.time()
            cursor.string_span()  # frame_id
            fields, position = cursor.strings(), cursor.sequence(cdr.PRIMITIVES["float64"])
            cursor.sequence(cdr.PRIMITIVES["float64"])  # velocity
            effort = cursor.sequence(cdr.PRIMITIVES["float64"])[:1]
            names[topic] = [*fields, *(["effort"] if effort else [])]
            rows[topic].append((stamp_ns * 1e-9, log_ns * 1e-9, *position, *effort))
        elif topic == "/voltage_command":
            commands.append((log_ns * 1e-9, cdr.parse_float64(data)))
        elif topic == "/diagnostics":
            for status in deserialize_message(data, DiagnosticArray).status:
                diagnostics.append((log_ns * 1e-9, status))
    joints = {}
    for topic, values in rows.items():
        table = np.array(values, dtype=float).reshape(-1, 2 + len(names.get(topic, [])))
        joints[topic] = (table[:, 0], table[:, 1],
                         {n: table[:, 2 + i] for i, n in enumerate(names.get(topic, []))})
    table = np.array(commands, dtype=float).reshape(-1, 2)
    return Bag(joints, (table[:, 0], table[:, 1]), diagnostics)


def values(status: object) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def last_counts(bag: Bag, node: str, until: float = np.inf) -> dict[str, int]:
    """The counters of ``node``'s last status logged before ``until`` [s]."""
    latest = [s for t, s in bag.status(node) if t < until]
    assert latest, f"no /diagnostics of {node} before {until}"
    return {k: int(v) for k, v in values(latest[-1]).items() if v.isdigit()}


def tracking_error(bag: Bag, start: float, end: float) -> float:
    """The median |error| of controller_state's samples stamped in [start, end) [s]. The median,
    not the RMS: a loaded machine stalls the plant now and then, its stage standing still while
    the reference moves on, and those few samples' errors are the machine's, not the loop's."""
    stamps, _, state = bag.joints["/controller_state"]
    inside = (stamps >= start) & (stamps < end)
    assert np.count_nonzero(inside) > 100, f"too few samples in [{start}, {end})"
    return float(np.median(np.abs(state["error"][inside])))


def missing_samples(stamps: np.ndarray, start: float, end: float) -> tuple[int, int]:
    """In the displacement stamps [s] between ``start`` and ``end``: (samples missing in gaps of
    fewer than MAX_LAG periods: lost; samples missing in longer gaps: the ticks the plant skipped,
    MAX_LAG or more each time (DeadlineLoop), or a cut)."""
    inside = np.sort(stamps[(stamps >= start) & (stamps < end)])
    gaps = np.round(np.diff(inside) / PERIOD).astype(int) - 1
    return int(np.sum(gaps[(gaps > 0) & (gaps < MAX_LAG)])), int(np.sum(gaps[gaps >= MAX_LAG]))


STARVED = 0.02  # of the plant's ticks skipped (its own record): the machine's stall, not the link's


def require_plant_ticks(result: dict[str, object], start: float, end: float,
                        starved: float = STARVED) -> None:
    """Skip, saying the figure, where the plant skipped more than ``starved`` of its ticks
    between ``start`` and ``end`` [s] in its own record (its host's CPU, whatever the link did):
    what the caller asserts is then the machine's. docs/hosts.md has the loaded runs."""
    stamps = result["plant"].joints["/displacement"][0]
    _, skipped = missing_samples(stamps, start, end)
    share = skipped * PERIOD / (end - start)
    if share > starved:
        pytest.skip(f"the plant skipped {share:.1%} of its ticks in [{start:.1f}, {end:.1f}) s:"
                    " this machine starved it")


def check_cut(result: dict[str, object], down: float, up: float, label: str) -> dict[str, float]:
    """What both sides did about one cut from ``down`` to ``up`` [wall s]: the asserts common
    to every cut; returns its figures."""
    plant, controller = result["plant"], result["controller"]
    # The plant's watchdog: the command it held (its samples' effort) went to 0 V within
    # command_timeout of the cut, and stayed there until the link came back.
    stamps, log_times, x = plant.joints["/displacement"]
    cut = (stamps > down) & (stamps < up)
    held = stamps[cut & (x["effort"] == 0.0)] if "effort" in x else np.array([])
    assert held.size, f"{label}: the plant never held 0 V during the cut"
    plant_hold = held[0] - down
    assert plant_hold < TIMEOUT + LATE, f"{label}: plant at 0 V {plant_hold:.3f} s after the cut"
    moved = cut & (stamps > held[0] + LATE) & (x["effort"] != 0.0)
    assert not moved.any(), (f"{label}: the plant applied commands during the cut: at"
                             f" {stamps[moved][:5] - down} s, published"
                             f" {log_times[moved][:5] - stamps[moved][:5]} s after their stamps")
    # The controller's watchdog: 0 V published within displacement_timeout and the check.
    times, commands = controller.commands
    zero = times[(times > down) & (times < up) & (commands == 0.0)]
    assert zero.size, f"{label}: the controller never published 0 V during the cut"
    controller_hold = zero[0] - down
    assert controller_hold < TIMEOUT + WATCHDOG_CHECK + LATE, (
        f"{label}: controller at 0 V {controller_hold:.3f} s after the cut")
    # ... and said so (WARN), each on its own side: holding while the 1 Hz report came in the
    # cut, else the trip in the first report after it (/diagnostics do not cross a cut link)
    for bag, node, stream in ((controller, "/controller", "displacement"),
                              (plant, "/plant", "command")):
        said = [s for t, s in bag.status(node) if down < t < up + 1.0 + LATE]
        assert any(ord(s.level) == 1 and (f"{stream} stopped" in s.message
                                          or f"{stream} timeouts since the last" in s.message)
                   for s in said), f"{label}: {node}'s /diagnostics: {[s.message for s in said]}"
    # ... and counted the trip (at least this one: a starved process trips its watchdog too)
    for bag, node, counter in ((controller, "/controller", "displacement_timeouts"),
                               (plant, "/plant", "command_timeouts")):
        after = last_counts(bag, node, up + 1.0 + LATE)[counter]
        assert after > last_counts(bag, node, down)[counter], f"{label}: {node} {counter}"
    # The controller's bag: displacement has the cut's gap, nothing else lost around it (a
    # reliable writer repairs what it still holds: the last REALTIME_STREAM_DEPTH samples).
    seen, _, _ = controller.joints["/displacement"]
    gap = np.diff(np.sort(seen[(seen > down - 1.0) & (seen < up + 1.0)]))
    assert gap.max(initial=0.0) > (up - down) - 0.1 - LATE, f"{label}: no gap in the bag"
    lost, _ = missing_samples(seen, down - BEFORE, down)
    assert lost == 0, f"{label}: {lost} samples lost before the cut"
    back = float(np.min(seen[seen > up], initial=np.inf))
    lost, _ = missing_samples(seen, back, back + AFTER[1])
    assert lost == 0, f"{label}: {lost} samples lost after the link returned"
    # Tracking before the cut, and after the link returns (the learning's memory after its next
    # update): test_tracking_after_a_cut_within_2x_of_before
    before = tracking_error(controller, down - BEFORE, down)
    after = tracking_error(controller, back + AFTER[0], back + AFTER[1])
    figures = {"plant_hold_ms": 1e3 * plant_hold, "controller_hold_ms": 1e3 * controller_hold,
               "before_um": 1e6 * before, "after_um": 1e6 * after,
               "back_ms": 1e3 * (back - up)}
    print(f"\n{label}: " + ", ".join(f"{k} {v:.3g}" for k, v in figures.items()))
    return figures


def environment(ros_env: dict[str, str], **values: str) -> dict[str, str]:
    env = {**ros_env, **values}
    for name in ("ROS_STATIC_PEERS",):
        if name not in values:
            env.pop(name, None)
    return env


@pytest.fixture(scope="module")
def subnet(link: Link, ros_env: dict[str, str],
           tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """SUBNET discovery: a 0.5 s and a 5 s cut, then a link that flaps for 10 s; the run's
    bags, times, and each cut's figures (the asserts common to every cut passed)."""
    link.route_multicast(True)
    env = environment(ros_env, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET")
    down_every, every, flapping = FLAP

    def script(hosts: Hosts) -> dict[str, object]:
        times: dict[str, object] = {}
        time.sleep(BEFORE)  # then each cut's after window is the next one's before window
        for label, seconds in (("cut 0.5 s", 0.5), ("cut 5 s", 5.0)):
            down = link.down()
            time.sleep(seconds)
            times[label] = (down, link.up())
            time.sleep(AFTER[1] + LATE)
        flaps, start = [], time.time()
        while time.time() - start < flapping:
            flaps.append((link.down(), None))
            time.sleep(down_every)
            flaps[-1] = (flaps[-1][0], link.up())
            time.sleep(max(0.0, start + len(flaps) * every - time.time()))
        times["flaps"] = flaps
        time.sleep(1.5)  # the plant's next /diagnostics
        return times

    result = run_hosts(link, env, tmp_path_factory.mktemp("subnet"), script)
    result["figures"] = {label: check_cut(result, *result["times"][label], label)
                         for label in ("cut 0.5 s", "cut 5 s")}
    return result


@pytest.fixture(scope="module")
def static_peers(link: Link, ros_env: dict[str, str],
                 tmp_path_factory: pytest.TempPathFactory) -> dict[str, object]:
    """ROS_STATIC_PEERS with multicast unrouted (SUBNET's multicast reaches no one): a 0.5 s
    cut."""
    link.route_multicast(False)
    env = environment(ros_env, ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
                      ROS_STATIC_PEERS=";".join(link.addresses))

    def script(hosts: Hosts) -> dict[str, object]:
        time.sleep(BEFORE)
        down = link.down()
        time.sleep(0.5)
        times = {"cut 0.5 s": (down, link.up())}
        time.sleep(AFTER[1] + 1.0)  # and the first report after the cut
        return times

    result = run_hosts(link, env, tmp_path_factory.mktemp("static_peers"), script)
    result["figures"] = {"cut 0.5 s": check_cut(result, *result["times"]["cut 0.5 s"],
                                                "static peers, cut 0.5 s")}
    return result


def test_subnet_discovery_tracks_and_rides_out_cuts(subnet: dict[str, object]) -> None:
    """Tracking as on one host; each cut's asserts passed in check_cut."""
    assert subnet["figures"]["cut 0.5 s"]["before_um"] < 1e6 * ONE_HOST_ERROR


def test_a_flapping_link_holds_the_loop_and_its_stale_steps_are_counted(
        subnet: dict[str, object]) -> None:
    """Down 20 ms every 200 ms for 10 s: the plant steps on held or forecast commands meanwhile
    and counts each such step as stale; nothing crashes, the bag loses only what was sent while
    the link was down."""
    plant, controller, flaps = subnet["plant"], subnet["controller"], subnet["times"]["flaps"]
    down_every = FLAP[0]
    first_flap, last_flap = flaps[0][0], flaps[-1][1]
    at_flaps = last_counts(plant, "/plant", first_flap)
    after_flaps = last_counts(plant, "/plant")
    stale = after_flaps["stale"] - at_flaps["stale"]
    assert stale >= 0.5 * len(flaps) * down_every / PERIOD, (stale, len(flaps))
    # The controller's bag: nothing lost outside the flapping; within it, at most the time down.
    seen, _, _ = controller.joints["/displacement"]
    lost, _ = missing_samples(seen, first_flap - 1.0, first_flap)
    assert lost == 0
    lost, skipped = missing_samples(seen, first_flap, last_flap + 0.2)
    published = plant.joints["/displacement"][0]
    published = published[(published >= first_flap) & (published < last_flap + 0.2)]
    unrecorded = np.setdiff1d(published, seen).size
    print(f"\nflapping: {len(flaps)} times {1e3 * down_every:.0f} ms down, {stale} stale plant"
          f" steps, {lost} samples lost in short gaps, {skipped} in long ones, {unrecorded} of"
          f" the plant's {published.size} not in the controller's bag")
    assert lost + skipped <= len(flaps) * (down_every + LATE) / PERIOD


def test_static_peers_track_across_the_link(static_peers: dict[str, object]) -> None:
    """Static peers with multicast unrouted: tracking as on one host; the cut's asserts passed
    in check_cut."""
    assert static_peers["figures"]["cut 0.5 s"]["before_um"] < 1e6 * ONE_HOST_ERROR


def test_a_flapping_link_trips_no_watchdog(subnet: dict[str, object]) -> None:
    """20 ms down is inside both watchdogs' timeouts, the loop's inputs are best-effort (a
    sample lost in a drop holds back none after it, as a reliable reader's would until the
    repair) and the ends ask for each other's address again within ARP_RETRY_MS: neither
    watchdog trips while the link flaps, where the machine gave the plant every tick (a stall
    of the MAX_LAG periods the plant skips at once, beside a drop and the ip command's time,
    reaches the 0.1 s timeout whatever the link does)."""
    first_flap, last_flap = subnet["times"]["flaps"][0][0], subnet["times"]["flaps"][-1][1]
    trips = {}
    for bag, node, counter in ((subnet["plant"], "/plant", "command_timeouts"),
                               (subnet["controller"], "/controller", "displacement_timeouts")):
        trips[node] = last_counts(bag, node)[counter] - last_counts(bag, node, first_flap)[counter]
    print(f"\nflapping: watchdog trips {trips} in {len(subnet['times']['flaps'])} flaps")
    require_plant_ticks(subnet, first_flap, last_flap + 1.0, starved=0.0)
    assert trips == {"/plant": 0, "/controller": 0}


def test_tracking_after_a_cut_within_2x_of_before(subnet: dict[str, object],
                                                  static_peers: dict[str, object]) -> None:
    """1-3 s after the link returns (and the learning's memory after its next update) the
    median error is within 2 x of the 2 s before the cut, every cut of both runs; and in the
    second after the flapping, of the 2 s before the first cut; where the machine gave the
    plant its ticks (a starved plant's stage stands while the reference runs on)."""
    first = min(min(f["times"]["cut 0.5 s"]) for f in (subnet, static_peers))
    for run in (subnet, static_peers):
        require_plant_ticks(run, first - BEFORE, run["plant"].joints["/displacement"][0].max())
    figures = {**subnet["figures"], **{f"static peers, {label}": f
                                       for label, f in static_peers["figures"].items()}}
    ratios = {label: f["after_um"] / f["before_um"] for label, f in figures.items()}
    last_flap = subnet["times"]["flaps"][-1][1]
    ratios["after the flapping"] = 1e6 * tracking_error(
        subnet["controller"], last_flap + 0.5, last_flap + 1.5) / subnet["figures"][
            "cut 0.5 s"]["before_um"]
    print(f"\nafter / before a cut: {ratios}")
    assert all(ratio < 2.0 for ratio in ratios.values()), ratios
