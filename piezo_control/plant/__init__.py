"""The simulated stage: its models' equations (:mod:`.models`), the signal chain, the presets,
the plant node's runtime and configuration, the load schedule. Nothing of the controller's.
"""
