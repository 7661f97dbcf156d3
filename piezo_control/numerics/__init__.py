"""Numerics shared by the controller and the simulated plant: numba's cached compilation
(:mod:`.jit`) and the compiled clamp (:mod:`.bounds`). Nothing here knows a plant or a law.
"""
