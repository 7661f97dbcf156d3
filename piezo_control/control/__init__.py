"""The controller: the laws (:mod:`.laws`), the layers around them (learning, feedforward,
notch, forecast), the compiled step and its layouts, the controller and its runtime, the
reference buffer. It imports nothing of the simulated plant, of matplotlib or of scipy.
"""
