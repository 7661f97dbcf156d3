"""What a control law gives the controller: :class:`Law`, the registry's entry, and
:class:`LawConfig`, the base of its parameters' section.

The compiled step calls the law of the gains' ``mode`` through :func:`Law.command`'s form

    command(gains, state, reference, x1, x2, low, high, dt) -> (u, state)

on the law's own gains and state (NamedTuples: their layouts are written from their fields,
:mod:`piezo_control.numerics.packing`). Everything else the controller does with a law (its
gains from the configuration, its initial state, the bumpless transfer onto it, its state after
a change of its parameters) goes through the same entry.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

from piezo_control.params.config import Config


class LawSetting(NamedTuple):
    """What a law's gains take from the rest of the configuration.

    Attributes
    ----------
    voltage_min, voltage_max : float
        The command's limits [V].
    friction_fed_forward : bool
        A feedforward carries the stage's friction (``feedforward lugre``): a law that
        compensates friction itself leaves its own term out.
    adaptation : float
        The factor on adaptation rates, kappa of eq. (L5) while a period is learned, else 1.
    """

    voltage_min: float
    voltage_max: float
    friction_fed_forward: bool = False
    adaptation: float = 1.0


class LawConfig(Config):
    """Base of a law's section of the configuration: what the controller asks of it."""

    def gains(self, setting: LawSetting) -> Any:
        """The law's gains NamedTuple, as its compiled ``command`` reads them.

        Parameters
        ----------
        setting : LawSetting
            The limits and layers around the law.

        Returns
        -------
        NamedTuple
            Of the law's ``gains`` type.
        """
        raise NotImplementedError

    def initial_state(self) -> Any:
        """The law's state NamedTuple at a reset."""
        raise NotImplementedError

    @property
    def feedforward_spring(self) -> float:
        """What the law itself feeds forward of xm [V/m], taken off the feedforward's w_0 of
        eq. (H1); 0 for a law that feeds nothing forward."""
        return 0.0

    def cannot_act(self) -> str | None:
        """Why this law outputs 0 V whatever the error (the runtime warns), or None."""
        return None


def unchanged(gains: Any, state: Any) -> Any:
    """The state as it is: a law whose state no parameter bounds."""
    return state


@dataclass(frozen=True)
class Law:
    """A control law as the registry (:data:`piezo_control.control.laws.registry.LAWS`) holds it.

    Attributes
    ----------
    name : str
        Its value of parameter ``mode``, and the name of its section of the configuration, of
        its gains in ``ControlGains.laws`` and of its state in ``ControllerState.laws``.
    summary : str
        Its words in the description of ``mode`` ("control law: PI, or ...").
    config : type[LawConfig]
        Its parameters' section.
    gains, state : type
        The NamedTuples of its gains and of the state it carries from sample to sample.
    command : Callable
        Compiled, ``(gains, state, reference, x1, x2, low, high, dt) -> (u, state)``: the
        command u [V] within [low, high] for the reference (a ReferencePoint: xm [m],
        xm' [m/s], xm'' [m/s^2]), the displacement x1 [m], its velocity estimate x2 [m/s] and
        the sample period dt [s].
    align : Callable
        ``(gains, state, command, reference, x1, x2, dt) -> state``: the bumpless transfer,
        the state whose next output for that sample, one period dt [s] later, is ``command``
        [V] (at a mode switch, a new feedforward, a resume).
    conform : Callable
        ``(gains, state) -> state``: the state after a change of the law's parameters (the
        adaptive law projects its estimates into new bounds).
    """

    name: str
    summary: str
    config: type[LawConfig]
    gains: type
    state: type
    command: Callable[..., tuple[float, Any]]
    align: Callable[..., Any]
    conform: Callable[[Any, Any], Any] = unchanged
