"""The paper's experiments (SPEC section 5): cases, the offline pipeline and the report.

ROS-free, above core and bags: it records and analyses runs as bags. ros/reproduction.py runs
the same cases through the nodes; cli/reproduce.py is the verb.
"""
