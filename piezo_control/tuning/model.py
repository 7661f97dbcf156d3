"""The stage as one identification record shows it: eq. (10), the first mode, the friction and
hysteresis fits, the sensor noise, and from them a model the offline core can run.

The record is the identification program's (piezo_control.references.excitation) through the
stage: piezo_control.analysis.identify fits eq. (10) and both feedforwards to its sections,
identify_resonance (eq. (F2)) the mode to its sweep. The sensor noise comes from the rests
(0 V held): the spread of the A/D's levels the reading takes there.

The model (:meth:`IdentifiedStage.preset`) is LuGre's (eq. (1)-(5)) in command volts: the mode's
small-signal stiffness k + s0 and damping from the sweep, the sliding stiffness k from eq. (10)
(KE / theta1 is the static gain), the bristles from the friction fit, behind the paper's signal
chain (px300's: amplifier of gain 10 at 75 V, 12-bit A/D over +/-5 V, 41.67 mV/um) with the
measured noise. It stands for the true stage in every simulation of the design.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from piezo_control.analysis.identify import (
    HysteresisFit,
    Identification,
    LuGreFit,
    commanded_samples,
    fit_record,
)
from piezo_control.analysis.simulation import Run
from piezo_control.plant.presets import PX300, Preset

RADIUS = 4.3e-6  # [m] of eq. (H1)'s plays: eight span a +/-50 um loop (feedforward_radius)
SETTLED = 0.25  # [s] of each rest left out at its start (the stage rings down)
AMPLIFIER = PX300.chain.amplifier  # the signal chain assumed: px300's, the paper's


@dataclass(frozen=True)
class Record:
    """An identification record: the reading at each sample and the command held after it.

    Parameters
    ----------
    time : numpy.ndarray
        t_k [s].
    displacement : numpy.ndarray
        The sensor's reading [m].
    command : numpy.ndarray
        u_k [V], held over [t_k, t_k+1).
    """

    time: np.ndarray
    displacement: np.ndarray
    command: np.ndarray

    @property
    def period(self) -> float:
        """The sample period [s]: the median step of the stamps."""
        return float(np.median(np.diff(self.time)))


def record_of_run(run: Run) -> Record:
    """The record of a bag's run: the samples whose command is known (a recorder may hear the
    first samples before the first command; the last sample's is not known).

    Parameters
    ----------
    run : Run
        An open-loop run (piezo_control.bags.runs.read_run).

    Returns
    -------
    Record

    Raises
    ------
    ValueError
        Fewer than two samples with a known command (commanded_samples: a sample missing
        inside takes the next known command).
    """
    samples = commanded_samples(run.command)
    time = run.time[samples.keep]
    return Record(time - time[0], run.displacement[samples.keep], samples.command)


def offline_record(preset: Preset, period: float = 1e-3, seed: int = 0) -> Record:
    """The identification program through ``preset`` offline (the excitation node's record).

    Parameters
    ----------
    preset : Preset
        The stage.
    period : float, optional
        T [s]; 1 ms by default.
    seed : int, optional
        Of the sensor noise; 0 by default.

    Returns
    -------
    Record
    """
    from piezo_control.plant.stage import Stage
    from piezo_control.references.excitation import program_commands

    commands = program_commands(period)
    stage = Stage(preset, seed)
    measured = np.empty(commands.size)
    for k, command in enumerate(commands):
        measured[k] = stage.measure()
        stage.step(float(command), period)
    return Record(np.arange(commands.size) * period, measured, commands)


def quantised_noise(readings: np.ndarray, lsb: float) -> float:
    """The standard deviation [m] of white noise on a constant seen through an A/D of step
    ``lsb`` [m]: the maximum likelihood of the counts at each level (a normal's mass between
    the level's edges), which holds where the noise is well below a step as above it.

    Parameters
    ----------
    readings : numpy.ndarray
        Readings of a position held still [m].
    lsb : float
        The A/D's step [m].

    Returns
    -------
    float
        [m]; 0 when every reading is on one level.
    """
    from scipy.optimize import minimize
    from scipy.stats import norm

    # the levels' numbers from the lowest (the A/D's grid may sit off 0 by half a step)
    levels, counts = np.unique(np.round((readings - readings.min()) / lsb), return_counts=True)
    if levels.size == 1:
        return 0.0

    def unlikely(p: np.ndarray) -> float:
        spread = math.exp(p[1])
        mass = norm.cdf((levels + 0.5 - p[0]) / spread) - norm.cdf((levels - 0.5 - p[0]) / spread)
        return -float(np.sum(counts * np.log(np.maximum(mass, 1e-300))))

    mean = float(np.average(levels, weights=counts))
    spread = max(math.sqrt(float(np.average((levels - mean) ** 2, weights=counts))), 0.1)
    best = minimize(unlikely, [mean, math.log(spread)], method="Nelder-Mead")
    return math.exp(best.x[1]) * lsb


def rest_noise(record: Record, lsb: float) -> float:
    """The sensor noise's standard deviation [m] from the record's rests (0 V held for 0.25 s
    or more, their first SETTLED s left out, the position still): :func:`quantised_noise` of
    each, in quadrature over them.

    Parameters
    ----------
    record : Record
        The identification record.
    lsb : float
        The A/D's step in displacement [m].

    Returns
    -------
    float
        [m], 0 if no rest is found.
    """
    from piezo_control.analysis.identify import record_sections

    sections = record_sections(record.time, record.command)
    skip = round(SETTLED / record.period)
    gaps = [(a.stop, b.start) for a, b in zip(sections[:-1], sections[1:])]
    gaps.append((sections[-1].stop, record.command.size))
    rests = [record.displacement[start + skip:stop] for start, stop in gaps
             if stop - start > skip + 10]
    if not rests:
        return 0.0
    return math.sqrt(float(np.mean([quantised_noise(rest, lsb) ** 2 for rest in rests])))


@dataclass(frozen=True)
class IdentifiedStage:
    """What the record says of the stage.

    Parameters
    ----------
    period : float
        The sample period [s].
    dynamics : Identification
        Eq. (10) on the record's first fast section.
    lugre, hysteresis : LuGreFit or HysteresisFit, or None
        The feedforward fits on its longest slow section (None: refused).
    frequency : float
        The first mode's undamped frequency [Hz].
    damping : float
        Its damping ratio.
    gain : float
        Small-signal gain, command to displacement at DC [m/V].
    mode_source : str
        Where the mode came from: ``sweep`` (eq. (F2)) or ``eq. (10)`` (the sweep did not show
        it inside its band).
    noise : float
        The sensor noise's standard deviation [m].
    lsb : float
        The A/D's step in displacement [m].
    delay : int, optional
        The samples by which the stage applies each command late, as the sweep's phase shows
        it against the mode's (:func:`command_delay`); 0 by default.
    """

    period: float
    dynamics: Identification
    lugre: LuGreFit | None
    hysteresis: HysteresisFit | None
    frequency: float
    damping: float
    gain: float
    mode_source: str
    noise: float
    lsb: float
    delay: int = 0

    @property
    def sliding_stiffness(self) -> float:
        """k [V/m]: eq. (10)'s theta1 / KE, the inverse of the static gain in sliding."""
        return self.dynamics.theta1 / self.dynamics.ke

    @property
    def bristle_stiffness(self) -> float:
        """s0 [V/m]: the presliding stiffness above k, at least 0 (the friction fit's, or the
        difference of the sweep's small-signal stiffness and k)."""
        small_signal = 1.0 / self.gain
        if self.lugre is not None:
            return min(self.lugre.bristle_stiffness, max(small_signal - self.sliding_stiffness,
                                                         0.05 * small_signal))
        return max(small_signal - self.sliding_stiffness, 0.05 * small_signal)

    @property
    def wn(self) -> float:
        """The mode [rad/s]."""
        return 2.0 * math.pi * self.frequency

    @property
    def ke(self) -> float:
        """KE of eq. (10) as the mode and the small-signal gain give it [m/(s^2 V)]:
        wn^2 times the gain (the chirp's fit of KE mixes sliding and presliding)."""
        return self.wn**2 * self.gain

    def preset(self, mass: float = 1.0, stiffness: float = 1.0, gain: float = 1.0,
               damping: float = 1.0) -> Preset:
        """The identified stage as LuGre's model behind px300's chain, its mass, stiffness,
        gain and damping scaled by the factors given (the design's robustness checks).

        Parameters
        ----------
        mass, stiffness, gain, damping : float, optional
            Factors on the identified m, k (and s0), K_E and the mode's damping; 1 by
            default.

        Returns
        -------
        Preset
            Named ``identified``.
        """
        from piezo_control.plant.models.lugre import LuGreParams

        friction = self.lugre
        fc = friction.coulomb if friction else 0.05
        fs = max(friction.stiction if friction else fc, fc)
        vs = friction.stribeck_velocity if friction else 1e-4
        s0 = self.bristle_stiffness
        k = self.sliding_stiffness
        m = (k + s0) / self.wn**2  # [V s^2/m]
        total_damping = 2.0 * self.damping * damping * math.sqrt((k + s0) * m)
        s1 = min(friction.bristle_damping if friction else 0.0, total_damping)
        volts = 1.0 / AMPLIFIER.gain  # the model's force unit: a command volt
        model = LuGreParams(sigma0=s0 * stiffness, sigma1=s1 * stiffness,
                            sigma2=total_damping - s1, coulomb_force=fc, stiction_force=fs,
                            stribeck_velocity=vs, mass=m * mass, force_per_volt=volts * gain,
                            stiffness=k * stiffness)
        base = replace(PX300, name="identified", model=model,
                       description="the identified stage: LuGre, eq. (1)-(5), in command volts")
        from piezo_control.plant.random_stages import zeroed

        return zeroed(base).with_sensor_noise(self.noise * PX300.chain.sensor.gain)


MOST_DELAY = 3  # [samples] the delays command_delay tells apart (0 to this)


def command_delay(command: np.ndarray, displacement: np.ndarray, period: float,
                  frequency: float, damping: float) -> int:
    """The whole samples d by which each command comes late: of 0 to MOST_DELAY, the d whose
    phase, the mode's behind the zero-order hold times z^-d, is nearest the sweep's measured
    phase (the H1 estimate), weighted by its coherence, over the bins within a factor
    RESONANCE_SPAN of the mode (the magnitude fit of the mode sees no delay)."""
    from piezo_control.analysis.frequency_response import RESONANCE_SPAN, estimate
    from piezo_control.tuning.loop import Mode

    g = estimate(command, displacement, period)
    near = (g.frequency > frequency / RESONANCE_SPAN) & (g.frequency < frequency * RESONANCE_SPAN)
    f, measured, weight = g.frequency[near], g.response[near], g.coherence[near]
    z = np.exp(2j * math.pi * f * period)
    mode = Mode(frequency, damping, 1.0, period).response(z)

    def mismatch(d: int) -> float:
        phase = np.angle(measured / (mode * z ** (-float(d))))
        return float(np.sum(weight * (1.0 - np.cos(phase))))

    return min(range(MOST_DELAY + 1), key=mismatch)


def identify_stage(record: Record) -> IdentifiedStage:
    """Every fit of the record (piezo_control.analysis.identify.fit_record, identify_resonance)
    and its sensor noise.

    Parameters
    ----------
    record : Record
        The identification program's record.

    Returns
    -------
    IdentifiedStage
    """
    from piezo_control.analysis.frequency_response import identify_resonance

    time, x1, u = record.time, record.displacement, record.command
    fitted = fit_record(time, x1, u, RADIUS)
    dynamics = fitted.dynamics
    period = record.period
    sweep = fitted.sections["resonance"].of(u, x1)
    delay = 0
    try:
        mode = identify_resonance(*sweep, period)
        frequency, damping, gain, source = mode.frequency, mode.damping, mode.gain, "sweep"
        delay = command_delay(*sweep, period, frequency, damping)
    except ValueError:  # no peak inside the sweep's band: the mode of eq. (10)
        wn = math.sqrt(max(dynamics.theta1, 1.0))
        frequency, gain, source = wn / (2.0 * math.pi), dynamics.ke / wn**2, "eq. (10)"
        damping = min(max(dynamics.theta2 / (2.0 * wn), 0.01), 0.5)
    lugre = fitted.lugre
    if lugre is not None:  # a Stribeck velocity past the range: g is fs at every speed alike
        from piezo_control.control.config import CONTROLLER_PARAMS

        fastest = CONTROLLER_PARAMS["feedforward_stribeck_velocity"].high
        lugre = replace(lugre, stribeck_velocity=min(lugre.stribeck_velocity, fastest))
    chain = PX300.chain
    lsb = (chain.adc.high - chain.adc.low) / 2**chain.adc.bits / chain.sensor.gain
    return IdentifiedStage(period, dynamics, lugre, fitted.hysteresis, frequency,
                           damping, gain, source, rest_noise(record, lsb), lsb, delay)
