"""The reference sources: the waveforms (:mod:`.waveforms`), the reference generator's runtime,
the open-loop excitation program `piezo identify` fits, and both nodes' configurations.
"""
