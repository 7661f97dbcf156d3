"""The registry of the control laws: :data:`LAWS`, in the order of parameter ``mode``'s
choices; and what the controller gathers from it.

From the registry come the choices of ``mode`` and its sections of the configuration
(:mod:`piezo_control.control.config`), the laws' gains and states in the step's NamedTuples
(:class:`LawGains` in ``ControlGains.laws``, :class:`LawStates` in ``ControllerState.laws``,
so in their array layouts) and the compiled dispatch :func:`law_command` the step calls: numba
calls no function out of a tuple, so the dispatch is written from the registry as source
(:mod:`piezo_control.numerics.codegen`), one branch a law.
"""

from __future__ import annotations

from typing import NamedTuple

from piezo_control.control.laws.adaptive import ADAPTIVE
from piezo_control.control.laws.law import Law
from piezo_control.control.laws.pi import PI
from piezo_control.numerics.codegen import generated_module
from piezo_control.numerics.jit import compiled

#: The laws, each registered once here; a law's place is its ``mode`` index.
LAWS: tuple[Law, ...] = (PI, ADAPTIVE)

#: Each law's gains, under its name.
LawGains = NamedTuple("LawGains", [(law.name, law.gains) for law in LAWS])  # type: ignore[misc]
#: Each law's state, under its name: every law's is carried, the others' held while one runs.
LawStates = NamedTuple("LawStates", [(law.name, law.state) for law in LAWS])  # type: ignore[misc]


def dispatch_source() -> str:
    """``law_command``: the law of ``mode`` on its gains and state, the others' states held."""
    lines = ['"""The dispatch on the laws of piezo_control.control.laws.registry.LAWS, written',
             'by piezo_control.control.laws.registry.dispatch_source."""', "", "",
             "@compiled",
             "def law_command(mode, gains, states, reference, x1, x2, low, high, dt):"]
    for index, law in enumerate(LAWS):
        states = ", ".join("new" if other is law else f"states.{other.name}" for other in LAWS)
        call = (f"u, new = command_{law.name}(gains.{law.name}, states.{law.name}, reference,"
                " x1, x2, low, high, dt)")
        body = [call, f"return u, LawStates({states})"]
        if index < len(LAWS) - 1:
            lines += [f"    if mode == {index}:", *(f"        {line}" for line in body)]
        else:
            lines += [f"    {line}" for line in body]
    return "\n".join([*lines, ""])


_dispatch = generated_module(
    "law_dispatch", dispatch_source(),
    {"compiled": compiled, "LawStates": LawStates,
     **{f"command_{law.name}": law.command for law in LAWS}})

#: Compiled, ``(mode, gains: LawGains, states: LawStates, reference, x1, x2, low, high, dt) ->
#: (u, LawStates)``: :attr:`Law.command` of ``LAWS[mode]`` (see :class:`Law`).
law_command = _dispatch.law_command
