"""The package's executables, a module each with its ``main`` (``ros2 run piezo_control NAME``,
``piezo run NAME``): plant, controller, reference_generator, recorder, excitation, and the
compositions loop and lockstep_loop (plant, controller and reference generator in one process).

The node classes of ``__all__`` are imported from their modules on first use: the recorder
needs mcap, and a node loads only its own module.
"""

from __future__ import annotations

from piezo_control.lazy_exports import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "controller": ("ControllerNode",),
    "excitation": ("ExcitationNode",),
    "loop": ("LoopConfig", "LoopNode"),
    "plant": ("PlantNode",),
    "recorder": ("RecorderNode",),
    "reference_generator": ("ReferenceGeneratorNode",),
}, globals())
