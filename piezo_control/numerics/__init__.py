"""Numerics shared by the controller and the simulated plant: numba's cached compilation
(:mod:`.jit`: :data:`compiled`, :data:`compiled_nogil`), compiled functions written from
declarations (:mod:`.codegen`), the float-array layouts of NamedTuples (:mod:`.packing`) and the
compiled clamp (:mod:`.bounds`: :func:`clamp`). Nothing here knows a plant or a law.
"""

from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.codegen import generated_module
from piezo_control.numerics.jit import compiled, compiled_nogil
from piezo_control.numerics.packing import Layout, layout, replacing

__all__ = ["Layout", "clamp", "compiled", "compiled_nogil", "generated_module", "layout",
           "replacing"]
