"""The control laws of the paper, Section III, each a module: its parameters and typed
configuration (a :class:`~piezo_control.params.spec.Config`) and its compiled per-sample
functions. :mod:`piezo_control.control.controller` runs the law that ``mode`` names.

Conventions: x1 is the measured displacement [m] (from the sensor's zero), x2 its velocity
[m/s], u the command [V] the controller publishes.
"""
