"""Simulation and control of a piezo nanopositioning stage (Shieh, Lin, Huang and Teng, IEEE
Trans. Ind. Electronics 53(3), 2006) as a ROS 2 package.

The science is a ROS-free core in rooms by concern, each a subpackage whose ``__all__`` lists
its public names:

- :mod:`.numerics`: numba's cached compilation and the compiled clamp;
- :mod:`.params`: the parameter specs and typed configurations, the interface contract (joint,
  topics, depths), the parameter files;
- :mod:`.control`: the controller, its laws (PI, the adaptive law of eq. (15)-(17)) and the
  layers around them (learning, feedforward, notch, forecast);
- :mod:`.plant`: the simulated stage, its models (:mod:`.plant.models`, eq. (1)-(7)) and the
  plant node's runtime;
- :mod:`.references`: the waveforms, the reference generator, the identification program;
- :mod:`.safety`: the checks of bad input, the watchdogs, the diagnostics reports;
- :mod:`.analysis`: the offline closed loop, metrics, reports, identification, frequency
  responses;
- :mod:`.bags`: rosbag2 bags without rclpy, and runs as bags;
- :mod:`.experiments`: the paper's experiments.

The nodes are thin shells over it (:mod:`.ros`), and ``piezo`` is the command line
(:mod:`.cli`). This package imports none of its rooms, so that each loads only what it needs:
the controller runs without the simulated plant, the core without ROS.
"""
