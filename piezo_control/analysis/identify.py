"""Least-squares fit of the control model eq. (10) to an open-loop record (`piezo identify`).

    x2' = KE u - [theta0 sgn(x2) + theta1 x1 + theta2 x2 + theta3]                (10)

On a stiff stage x2' is small beside theta1 x1 and the A/D's steps make its estimate noisy, so
eq. (10) is solved for the well-measured displacement and fitted as

    x1 = (KE u - theta0 sgn(x2) - theta2 x2 - theta3 - x2') / theta1,

linear in (KE, theta0, theta2, theta3, 1) / theta1. x2 and x2' come from a Savitzky-Golay
filter (local cubic over ``window`` samples, non-causal: this is batch identification). The
excitation must reach the resonance for theta1 and KE to separate (the ``dynamics`` section of
piezo_control.references.excitation). Quality is the RMS of the displacement fit and of a free run
of eq. (10) with the fitted values. :func:`fit_record` fits every model on the section of an
identification record made for it.

:func:`fit_hysteresis` fits the inverse Prandtl-Ishlinskii feedforward eq. (H1)-(H2)
(piezo_control.control.feedforward) to the same record: u by least squares on the play operators
of the displacement, u = b + sum_i w_i P_{i r}[x1]. :func:`fit_lugre` fits the LuGre friction
feedforward eq. (H3)-(H4): u = b + a x2' + c x2 + k x1 + s0 z + s1 z', linear in those for a
given shape of z (the presliding length fc/s0, fs/fc and vs), which a grid searches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEFAULT_WINDOW = 7  # samples: passes the chirp up to 150 Hz, smooths the A/D steps


@dataclass(frozen=True)
class Identification:
    """Eq. (10) fitted to a record.

    Parameters
    ----------
    ke : float
        KE [m/(s^2 V)].
    theta0 : float
        [m/s^2].
    theta1 : float
        [1/s^2].
    theta2 : float
        [1/s].
    theta3 : float
        [m/s^2].
    fit_rms : float
        Of the displacement fit [m].
    simulation_rms : float
        Of a free run of eq. (10) against the record [m].
    samples : int
        In the record.
    """

    ke: float  # [m/(s^2 V)]
    theta0: float  # [m/s^2]
    theta1: float  # [1/s^2]
    theta2: float  # [1/s]
    theta3: float  # [m/s^2]
    fit_rms: float  # [m], displacement fit
    simulation_rms: float  # [m], free run of eq. (10) against the record
    samples: int

    def parameters(self) -> dict[str, float]:
        """The controller's initial-estimate parameters.

        Returns
        -------
        dict of str to float
            ``ke_initial`` .. ``theta3_initial``, SI units.
        """
        return {"ke_initial": self.ke, "theta0_initial": self.theta0,
                "theta1_initial": self.theta1, "theta2_initial": self.theta2,
                "theta3_initial": self.theta3}


def record_signals(time: np.ndarray, x1: np.ndarray, u: np.ndarray,
                   window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x2 and x2' of a record from a Savitzky-Golay filter (local cubic over ``window``
    samples), and the command as the stage answers it around each sample: u_k is held over
    [t_k, t_k+1), so around t_k the mean of u_k-1 and u_k.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    window : int
        The filter's length [samples], odd.

    Returns
    -------
    x2, accel, u_mid : numpy.ndarray
        x2 [m/s], x2' [m/s^2] and the command around each sample [V].
    """
    from scipy.signal import savgol_filter

    dt = float(np.median(np.diff(time)))
    x2 = savgol_filter(x1, window, 3, deriv=1, delta=dt)
    accel = savgol_filter(x1, window, 3, deriv=2, delta=dt)
    return x2, accel, np.concatenate([u[:1], 0.5 * (u[1:] + u[:-1])])


def fit(time: np.ndarray, x1: np.ndarray, u: np.ndarray, window: int = DEFAULT_WINDOW,
        sgn_width: float = 1e-3) -> Identification:
    """Fit eq. (10); ``sgn_width`` [m/s] smooths sgn(x2) as the controller does.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    window : int, optional
        The Savitzky-Golay filter's length [samples], odd; DEFAULT_WINDOW by default.
    sgn_width : float, optional
        [m/s]; 0: sgn itself.

    Returns
    -------
    Identification
    """
    x2, accel, u_mid = record_signals(time, x1, u, window)
    sgn = np.clip(x2 / sgn_width, -1.0, 1.0) if sgn_width > 0 else np.sign(x2)
    design = np.column_stack([u_mid, -sgn, -x2, -np.ones_like(x1), -accel])
    keep = slice(window, -window)  # the filter's ends are extrapolations
    coef, *_ = np.linalg.lstsq(design[keep], x1[keep], rcond=None)
    theta1 = 1.0 / coef[4]
    ke, th0, th2, th3 = (float(c * theta1) for c in coef[:4])
    values = np.array([ke, th0, theta1, th2, th3])
    return Identification(
        ke=ke, theta0=th0, theta1=float(theta1), theta2=th2, theta3=th3,
        fit_rms=float(np.sqrt(np.mean((design[keep] @ coef - x1[keep]) ** 2))),
        simulation_rms=_free_run_rms(time, x1, u, values, sgn_width),
        samples=int(x1.size),
    )


def _free_run_rms(time: np.ndarray, x1: np.ndarray, u: np.ndarray, coef: np.ndarray,
                  sgn_width: float) -> float:
    """Simulate eq. (10) with the fitted values under the recorded command (semi-implicit
    Euler at the sample period, 10 sub-steps) and compare with the recorded displacement."""
    ke, th0, th1, th2, th3 = coef
    dt = float(np.median(np.diff(time))) / 10
    x, v = float(x1[0]), 0.0
    predicted = np.empty_like(x1)
    for k, command in enumerate(u):
        predicted[k] = x
        for _ in range(10):
            sgn = max(-1.0, min(1.0, v / sgn_width)) if sgn_width > 0 else math.copysign(1.0, v)
            v += dt * (ke * command - th0 * sgn - th1 * x - th2 * v - th3)
            x += dt * v  # with the new v: symplectic Euler, stable for the stiff spring
    return float(np.sqrt(np.mean((predicted - x1) ** 2)))


@dataclass(frozen=True)
class HysteresisFit:
    """The inverse Prandtl-Ishlinskii feedforward of eq. (H1) fitted to a record.

    Parameters
    ----------
    radius : float
        r [m]: play operator i has radius i r.
    bias : float
        [V].
    weights : tuple of float
        [V/m], one per play.
    fit_rms : float
        Of the command [V].
    """

    radius: float  # [m], r: play operator i has radius i r
    bias: float  # [V]
    weights: tuple[float, ...]  # [V/m]
    fit_rms: float  # [V], of the command

    def parameters(self) -> dict[str, float]:
        """The controller's feedforward parameters (feedforward itself left as it is).

        Returns
        -------
        dict of str to float
            ``feedforward_radius``, ``feedforward_bias`` and ``feedforward_weight_<i>``, SI
            units.
        """
        return {"feedforward_radius": self.radius, "feedforward_bias": self.bias,
                **{f"feedforward_weight_{i}": w for i, w in enumerate(self.weights)}}


def play_outputs(x: np.ndarray, radius: float) -> np.ndarray:
    """(samples, PLAYS): P_{i r}[x] of eq. (H2) for i = 0..PLAYS-1, each starting at 0.

    Parameters
    ----------
    x : numpy.ndarray
        The displacement at each sample [m].
    radius : float
        r [m].

    Returns
    -------
    numpy.ndarray
        Each play's output at each sample [m].
    """
    from piezo_control.control.feedforward import PLAYS

    radii = radius * np.arange(PLAYS)
    out = np.empty((x.size, PLAYS))
    previous = np.zeros(PLAYS)
    for k, value in enumerate(x):
        previous = np.minimum(np.maximum(previous, value - radii), value + radii)
        out[k] = previous
    return out


def fit_hysteresis(x1: np.ndarray, u: np.ndarray, radius: float, skip: int = 0) -> HysteresisFit:
    """Least squares of eq. (H1): u on the play operators of the displacement x1 [m], the first
    ``skip`` samples (the plays' start from 0) left out. ValueError if the inverse it gives is
    not monotone (a cumulative sum of the weights <= 0: the record does not excite the
    hysteresis loop, or its radius does not fit it).

    Parameters
    ----------
    x1 : numpy.ndarray
        The displacement at each sample [m].
    u : numpy.ndarray
        The command at each [V].
    radius : float
        r [m] of the plays.
    skip : int, optional
        Samples left out at the start; 0 by default.

    Returns
    -------
    HysteresisFit

    Raises
    ------
    ValueError
        The inverse is not monotone.
    """
    design = np.column_stack([play_outputs(x1, radius), np.ones_like(x1)])[skip:]
    coef, *_ = np.linalg.lstsq(design, u[skip:], rcond=None)
    weights = coef[:-1]
    if not np.all(np.cumsum(weights) > 0.0):
        raise ValueError(f"the fitted inverse is not monotone (weights {weights.round(1)} V/m):"
                         " the record must sweep the hysteresis loop")
    return HysteresisFit(radius, float(coef[-1]), tuple(float(w) for w in weights),
                         float(np.sqrt(np.mean((design @ coef - u[skip:]) ** 2))))


@dataclass(frozen=True)
class LuGreFit:
    """The LuGre friction feedforward of eq. (H3)-(H4) fitted to a record, in volts of command.

    Parameters
    ----------
    bristle_stiffness : float
        s0 [V/m].
    bristle_damping : float
        s1 [V s/m].
    coulomb : float
        fc [V].
    stiction : float
        fs [V].
    stribeck_velocity : float
        vs [m/s].
    fit_rms : float
        Of the command [V].
    """

    bristle_stiffness: float  # s0 [V/m]
    bristle_damping: float  # s1 [V s/m]
    coulomb: float  # fc [V]
    stiction: float  # fs [V]
    stribeck_velocity: float  # vs [m/s]
    fit_rms: float  # [V], of the command

    def parameters(self) -> dict[str, float]:
        """The controller's feedforward parameters: ``feedforward_<field>``, SI units."""
        return {f"feedforward_{name}": getattr(self, name) for name in (
            "bristle_stiffness", "bristle_damping", "coulomb", "stiction", "stribeck_velocity")}


PRESLIDING = np.geomspace(1e-6, 1e-4, 21)  # [m], fc / s0
STICTION_RATIO = np.linspace(1.0, 2.0, 11)  # fs / fc
STRIBECK = np.geomspace(1e-5, 1e-2, 13)  # [m/s]


def fit_lugre(time: np.ndarray, x1: np.ndarray, u: np.ndarray, window: int = DEFAULT_WINDOW,
              skip: int = 0) -> LuGreFit:
    """Least squares of eq. (H3)-(H4) with the stage's inertia, damping and spring, over the
    grid of z's shape (PRESLIDING, STICTION_RATIO, STRIBECK), then polished from the grid's
    best by Nelder-Mead; x2 and x2' from a Savitzky-Golay filter as in fit(). The record must
    sweep the velocity from 0 to the fastest the stage will move, both ways (slow sines of
    several amplitudes): a constant speed (a triangle) fits only g at that speed. ValueError
    if no shape gives a friction that opposes the motion.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    window : int, optional
        The Savitzky-Golay filter's length [samples], odd; DEFAULT_WINDOW by default.
    skip : int, optional
        Samples left out at the start; 0 by default.

    Returns
    -------
    LuGreFit

    Raises
    ------
    ValueError
        No shape of z gives a friction that opposes the motion.
    """
    from scipy.optimize import minimize

    from piezo_control.control.feedforward import FeedforwardGains, bristle_trajectory

    dt = float(np.median(np.diff(time)))
    x2, accel, u_mid = record_signals(time, x1, u, window)
    u_mid = u_mid[max(window, skip):-window]

    def solve(shape: np.ndarray) -> tuple[float, np.ndarray]:
        """(RMS [V], coefficients) for shape = (log presliding length, fs / fc, log vs)."""
        length, ratio, vs = math.exp(shape[0]), shape[1], math.exp(shape[2])
        if ratio < 1.0:
            return math.inf, np.zeros(6)
        # fc = 1: z / length is the friction over fc, so its coefficient is fc itself
        gains = FeedforwardGains(0, 0.0, 0.0, 0.0, (0.0,) * 8, (1.0 / length, 0.0, 1.0, ratio, vs))
        z, rate = bristle_trajectory(gains, x2, dt)
        design = np.column_stack([np.ones_like(x1), accel, x2, x1, z / length,
                                  rate])[max(window, skip):-window]
        coef, *_ = np.linalg.lstsq(design, u_mid, rcond=None)
        if coef[4] <= 0.0:
            return math.inf, coef
        return float(np.sqrt(np.mean((design @ coef - u_mid) ** 2))), coef

    grid = [np.array([math.log(length), ratio, math.log(vs)]) for length in PRESLIDING
            for ratio in STICTION_RATIO for vs in STRIBECK]
    start = min(grid, key=lambda shape: solve(shape)[0])
    if not math.isfinite(solve(start)[0]):
        raise ValueError("no LuGre friction fits the record: it must move the stage both ways")
    shape = minimize(lambda shape: solve(shape)[0], start, method="Nelder-Mead",
                     options={"xatol": 1e-3, "fatol": 1e-7}).x
    rms, coef = solve(shape)
    length, fc = math.exp(shape[0]), float(coef[4])
    return LuGreFit(fc / length, max(float(coef[5]), 0.0), fc, float(shape[1]) * fc,
                    math.exp(shape[2]), rms)


RESTING = 0.25  # [s]: a command held this long separates two sections of a record
FAST_BAND = 0.025  # [s]: what a moving mean over this leaves of the command is its fast part
FAST_SHARE = 1e-3  # a section is fast if its fast part has more of its variance than this
FEEDFORWARD_SKIP = 1.0  # [s] of a section left out of the feedforward fits: plays, z from 0


@dataclass(frozen=True)
class RecordSection:
    """A stretch of a record between its rests.

    Parameters
    ----------
    start : int
        Its first sample.
    stop : int
        Past its last.
    slow : bool
        Its command has next to nothing above 1 / FAST_BAND.
    """

    start: int  # its first sample
    stop: int  # past its last
    slow: bool  # its command has next to nothing above 1 / FAST_BAND

    def of(self, *signals: np.ndarray) -> tuple[np.ndarray, ...]:
        """Each signal's samples of this section."""
        return tuple(signal[self.start:self.stop] for signal in signals)


def record_sections(time: np.ndarray, u: np.ndarray) -> list[RecordSection]:
    """The stretches of a record between its rests (the command held for RESTING s or more),
    each slow or fast: the sections of an identification program
    (piezo_control.references.excitation). Fast is by the share of the variance a moving mean
    over FAST_BAND leaves, not by the largest step: through the nodes a late command shows as a
    step of a few samples' worth.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    u : numpy.ndarray
        The command at each [V].

    Returns
    -------
    list of RecordSection
        In order; the whole record as one fast section if it has none.
    """
    dt = float(np.median(np.diff(time)))
    held = np.concatenate([[False], np.diff(u) == 0.0, [False]])  # u_k == u_k-1
    edges = np.flatnonzero(np.diff(held.astype(np.int8)))
    rests = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if (b - a) * dt >= RESTING]
    bounds = [0, *[k for rest in rests for k in rest], u.size]
    width = max(1, round(FAST_BAND / dt))
    sections = []
    for start, stop in zip(bounds[::2], bounds[1::2]):
        if stop - start > width:
            part = u[start:stop] - np.mean(u[start:stop])
            fast = part - np.convolve(part, np.ones(width) / width, mode="same")
            share = float(np.var(fast[width:-width]) / max(np.var(part), 1e-30))
            sections.append(RecordSection(int(start), int(stop), share <= FAST_SHARE))
    return sections or [RecordSection(0, u.size, False)]


@dataclass(frozen=True)
class RecordFit:
    """What `piezo identify` fits to a record, and on which of its sections: eq. (10) on the
    first fast one, the feedforwards on the longest slow one, the resonance on the last fast
    one; a record of one section (no rests) is fitted whole. ``refused``: why a feedforward
    could not be fitted. ``held_share``: of the feedforward section's steps, those that held
    the command of the step before (through the nodes, a command that came late; in bursts
    they bias the friction fit, see docs/control.md).

    Parameters
    ----------
    dynamics : Identification
        Eq. (10).
    hysteresis : HysteresisFit or None
        Eq. (H1); None if refused.
    lugre : LuGreFit or None
        Eq. (H3)-(H4); None if refused.
    sections : dict of str to RecordSection
        The ``dynamics``, ``feedforward`` and ``resonance`` sections.
    refused : dict of str to str
        ``hysteresis`` or ``lugre``: why it could not be fitted.
    held_share : float
        In [0, 1].
    """

    dynamics: Identification
    hysteresis: HysteresisFit | None
    lugre: LuGreFit | None
    sections: dict[str, RecordSection]  # dynamics, feedforward, resonance
    refused: dict[str, str]  # hysteresis, lugre -> why
    held_share: float


def fit_record(time: np.ndarray, x1: np.ndarray, u: np.ndarray, radius: float,
               window: int = DEFAULT_WINDOW) -> RecordFit:
    """Every fit of `piezo identify` on the sections of the record that suit it (RecordFit);
    ``radius`` [m] of eq. (H1)'s plays.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    radius : float
        r [m] of eq. (H1)'s plays.
    window : int, optional
        The Savitzky-Golay filter's length [samples], odd; DEFAULT_WINDOW by default.

    Returns
    -------
    RecordFit
    """
    found = record_sections(time, u)
    whole = RecordSection(0, u.size, False)
    fast = [section for section in found if not section.slow] or [whole]
    slow = [section for section in found if section.slow]
    chosen = {"dynamics": fast[0], "resonance": fast[-1],
              "feedforward": max(slow, key=lambda s: s.stop - s.start) if slow else whole}
    if len(found) == 1:
        chosen = dict.fromkeys(chosen, whole)
    dynamics = fit(*chosen["dynamics"].of(time, x1, u), window)
    t, x, command = chosen["feedforward"].of(time, x1, u)
    skip = int(t.searchsorted(t[0] + FEEDFORWARD_SKIP))
    hysteresis = lugre = None
    refused = {}
    try:
        hysteresis = fit_hysteresis(x, command, radius, skip=skip)
    except ValueError as error:
        refused["hysteresis"] = str(error)
    try:
        lugre = fit_lugre(t, x, command, window, skip=skip)
    except ValueError as error:
        refused["lugre"] = str(error)
    held = float(np.mean(np.diff(command) == 0.0))
    return RecordFit(dynamics, hysteresis, lugre, chosen, refused, held)


def write_parameter_file(result: Identification, path: Path, node: str = "/**/controller",
                         hysteresis: HysteresisFit | None = None, lugre: LuGreFit | None = None,
                         notch: dict[str, float] | None = None) -> None:
    """A ROS parameter file that seeds the adaptive controller's initial estimates, with
    ``hysteresis`` its feedforward's weights and with ``notch`` its output path's notch (from
    the identified resonance, Resonance.notch_parameters).

    Parameters
    ----------
    result : Identification
        Eq. (10)'s fit: the initial estimates.
    path : pathlib.Path
        The YAML file written.
    node : str, optional
        The file's node section; ``/**/controller`` by default.
    hysteresis : HysteresisFit or None, optional
        Its feedforward parameters too.
    lugre : LuGreFit or None, optional
        Its feedforward parameters too.
    notch : dict of str to float or None, optional
        ``notch_frequency`` [Hz] and ``notch_quality`` too.
    """
    import yaml

    header = (f"# Initial estimates of eq. (10) identified by `piezo identify` from an open-loop\n"
              f"# record: displacement fit RMS {result.fit_rms * 1e6:.3f} um, free-run RMS "
              f"{result.simulation_rms * 1e6:.3f} um over {result.samples} samples.\n")
    values = result.parameters()
    if hysteresis is not None:
        header += (f"# Feedforward eq. (H1) fitted to the same record: command fit RMS"
                   f" {hysteresis.fit_rms * 1e3:.1f} mV (set feedforward: hysteresis to use it).\n")
        values.update(hysteresis.parameters())
    if lugre is not None:
        header += (f"# Feedforward eq. (H3)-(H4) fitted to the same record: command fit RMS"
                   f" {lugre.fit_rms * 1e3:.1f} mV (feedforward: lugre, with mode adaptive).\n")
        values.update(lugre.parameters())
    if notch is not None:
        header += (f"# Notch eq. (N1) on the identified resonance, {notch['notch_frequency']:.1f}"
                   f" Hz (notch_frequency 0 turns it off).\n")
        values.update(notch)
    body = yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=False)
    path.write_text(header + body)

