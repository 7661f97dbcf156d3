"""Numerics shared by the controller and the simulated plant: numba's cached compilation
(:mod:`.jit`: :data:`compiled`, :data:`compiled_nogil`) and the compiled clamp
(:mod:`.bounds`: :func:`clamp`). Nothing here knows a plant or a law.
"""

from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled, compiled_nogil

__all__ = ["clamp", "compiled", "compiled_nogil"]
