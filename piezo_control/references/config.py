"""The parameters of the two reference sources: the reference generator's (waveform, preview)
and the excitation node's (the identification program), typed and tabled.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from piezo_control.params import interface
from piezo_control.params.config import Config, parameter, section, table
from piezo_control.params.forecast import ForecastConfig
from piezo_control.references import excitation
from piezo_control.references.scan import SCANS, ScanPattern
from piezo_control.references.waveforms import (
    BAND_WAVEFORMS,
    DEFAULT_EDGE_TIME,
    WAVEFORMS,
    Waveform,
)

# [m] the farthest a reference goes from the sensor's zero, |offset| + |amplitude|: +/-1 mm, more
# than a piezo nanopositioner's stroke (the presets': 100-240 um), so what it refuses is nonsense
# for any; one within it that the stage cannot reach saturates the controller, which says so.
REACH = 1e-3


@dataclass(frozen=True)
class ReferenceConfig(Config):
    """The reference generator's configuration: one field a parameter (its unit, range and
    description in :data:`REFERENCE_PARAMS`, listed in docs/interface.md); built by
    :meth:`Config.of`.

    Attributes
    ----------
    wave : Waveform or None
        The waveform of these parameters (a band's parameters only for a band's shape); None
        for a scan.
    scan : ScanPattern or None
        A scan's pattern (``waveform`` one of SCANS: both ``joints``, ``amplitude`` half the
        span, ``offset`` the centre of each, ``frequency`` the line rate); None otherwise.

    Raises
    ------
    ValueError
        A combination no waveform takes, e.g. an edge_time of half the period or more, or
        an excursion |offset| + |amplitude| beyond REACH.
    """

    joint: str = parameter(interface.JOINT, "", "the joint reference names", read_only=True)
    waveform: str = parameter("sine", "", "reference shape; raster, spiral, lissajous: a scan of"
                              " joints (piezo_control.references.scan), real time only",
                              choices=(*WAVEFORMS, *SCANS))
    # By default a reference that moves: 10 um at 1 Hz, well inside any preset's stroke.
    amplitude: float = parameter(10e-6, "m", "half the peak-to-peak excursion", -REACH, REACH)
    offset: float = parameter(0.0, "m", "centre of the excursion, from the sensor's zero",
                              -REACH, REACH)
    frequency: float = parameter(1.0, "Hz", "repetition frequency", 0.0, 1e4)
    edge_time: float = parameter(DEFAULT_EDGE_TIME, "s", "duration of a smoothed square edge"
                                 " or corner, of a sweep's, multisine's or noise's fade", 0.0,
                                 10.0)
    frequency_end: float = parameter(
        100.0, "Hz", "sweep, multisine, noise: the highest frequency f1 (frequency is f0)", 0.0,
        1e4)
    sweep_time: float = parameter(10.0, "s", "sweep: duration of one log chirp f0..f1, repeated",
                                  0.0, 1e5)
    seed: int = parameter(0, "", "noise: seed of its random phases", 0, 2**31 - 1)
    rate: float = parameter(
        1000.0, "Hz", "references per second, each at its instant (the controller interpolates"
        " them around each sample); under sim time every /clock tick is answered", 1.0, 1e5,
        read_only=True)
    # A few periods ahead: a controller in another process then has the references on both
    # sides of each sample however late a reference's wake-up or delivery is.
    preview: float = parameter(
        0.005, "s", "real time: each reference is published this long before its instant, so"
        " that the controller interpolates it to each sample (0: at its instant)", 0.0, 1.0,
        read_only=True)
    # Fewer wake-ups of the generator, not fewer references: each still has its own message.
    publish_period: float = parameter(
        0.0, "s", "real time: the generator wakes about this often (in whole references of"
        " 1/rate, at least one, at most preview's) and publishes every reference due by then,"
        " each one point at its own instant; 0: at each reference", 0.0, 1.0, read_only=True)
    joints: list[str] = parameter(
        ["x", "y"], "", "a scan's joints, fast then slow (one reference point names both)",
        read_only=True)
    lines: int = parameter(100, "", "a scan's lines (raster), turns (spiral) or fast periods"
                           " (lissajous) a frame of lines / frequency seconds", 2, 100000)
    turnaround: float = parameter(0.2, "", "a raster's smoothed share of each half line", 0.01,
                                  0.5)
    retrace: bool = parameter(False, "", "a raster images its retraces too (the slow axis"
                              " ramps); false: it steps during each retrace")
    wave: Waveform | None = field(init=False, repr=False, compare=False)
    scan: ScanPattern | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if (reach := abs(self.offset) + abs(self.amplitude)) > REACH:
            raise ValueError(f"|offset| + |amplitude| ({reach:g} m) must be at most {REACH:g} m:"
                             " beyond a nanopositioner's stroke")
        # Checks combinations one value cannot, e.g. edge_time against half the period.
        # The band's parameters go only to the shapes that read them, so a sine is one Waveform
        # whatever they are.
        if self.waveform in SCANS:
            if len(self.joints) != 2 or len(set(self.joints)) != 2 or not all(self.joints):
                raise ValueError(f"a scan needs 2 distinct joints, got {list(self.joints)}")
            object.__setattr__(self, "wave", None)
            object.__setattr__(self, "scan", ScanPattern(
                self.waveform, 2.0 * abs(self.amplitude), self.frequency, self.lines,
                self.turnaround, self.retrace, (self.offset, self.offset)))
            return
        band = ((self.frequency_end, self.sweep_time, self.seed)
                if self.waveform in BAND_WAVEFORMS else ())
        object.__setattr__(self, "wave", Waveform(self.waveform, self.amplitude, self.offset,
                                                  self.frequency, self.edge_time, *band))
        object.__setattr__(self, "scan", None)

    @property
    def pattern(self) -> Waveform | ScanPattern:
        """The waveform, or the scan's pattern."""
        return self.wave or self.scan

    @property
    def period(self) -> float:
        """The reference period 1 / rate [s]."""
        return 1.0 / self.rate

    @property
    def preview_samples(self) -> int:
        """``preview`` in whole references."""
        return round(self.preview * self.rate)

    @property
    def publish_samples(self) -> int:
        """References per wake-up of the generator: each goes out before its instant."""
        return max(1, min(round(self.publish_period * self.rate), self.preview_samples))


@dataclass(frozen=True)
class ExcitationConfig(Config):
    """The excitation node's configuration: one field a parameter (its unit, range and
    description in :data:`EXCITATION_PARAMS`, listed in docs/interface.md)."""

    joint: str = parameter(interface.JOINT, "", "the joint whose displacement samples it answers",
                           read_only=True)
    rate: float = parameter(1000.0, "Hz", "the plant's sample rate: the program has a command a"
                            " sample", 1.0, 1e5, read_only=True)
    amplitude: float = parameter(
        excitation.DEFAULT_AMPLITUDE, "V", "the program's largest command (its first sine);"
        " every section scales with it", 0.01, 10.0, read_only=True)
    subscribers: int = parameter(
        2, "", "voltage_command subscriptions (the plant's, a recorder's) to wait for: until"
        " then it holds 0 V and the program does not start, so a recorder has all of it", 1, 100,
        read_only=True)
    # its forecasts (eq. (P1)): the program's own next commands, as the controller's spec says
    forecast: ForecastConfig = section(ForecastConfig)

    @property
    def period(self) -> float:
        """The sample period 1 / rate [s]."""
        return 1.0 / self.rate
REFERENCE_PARAMS = table(ReferenceConfig)
EXCITATION_PARAMS = table(ExcitationConfig)
