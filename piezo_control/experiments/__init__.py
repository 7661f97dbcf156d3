"""The paper's experiments (Figs. 2, 5, 7-10): the cases, the offline pipeline
(:mod:`.reproduction`), the report (:mod:`.report`) and, beyond the paper, the controller
layers' tracking table (:mod:`.beyond`).

ROS-free, above the analysis and the bags: it records and analyses runs as bags.
ros/reproduction.py runs the same cases through the nodes; cli/reproduce.py is the verb.
The modules are not imported here: beyond (for `piezo demo` and `piezo bench`) needs neither
the bags nor mcap, which reproduction imports.
"""

__all__ = ["beyond", "report", "reproduction"]
