"""Offline work on runs: the closed loop without ROS (:mod:`.simulation`), tracking metrics,
the report of recorded runs, identification and frequency responses.
"""
