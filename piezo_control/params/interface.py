"""The interface contract: the joint, the topics, their types and depths.

Nodes, bags, sessions and analysis take these names from here; a hardware driver that keeps
them replaces the simulated plant.
"""

from __future__ import annotations

JOINT = "stage"  # the default joint name of displacement, reference and controller_state

DISPLACEMENT = "displacement"  # sensor_msgs/JointState: position [m], stamp = sampling instant
REFERENCE = "reference"  # trajectory_msgs/JointTrajectory: one point, xm, xm', xm''
VOLTAGE_COMMAND = "voltage_command"  # std_msgs/Float64: the command u [V]
# std_msgs/Float64MultiArray, a stage of several joints (the nodes' ``joints``): data[i] the
# command [V] of joints[i], no layout (ros2_control's forward_command_controller convention)
VOLTAGE_COMMANDS = "voltage_commands"
CONTROLLER_STATE = "controller_state"  # sensor_msgs/JointState: STATE_FIELDS by name
# trajectory_msgs/JointTrajectory, real time only: stamp = the sample a command answered, a point
# per later sample: effort = its predicted command [V], time_from_start = its time after the
# stamp (eq. (P1), control/forecast.py). Not recorded by default.
VOLTAGE_COMMAND_FORECAST = "voltage_command_forecast"
CLOCK = "/clock"  # rosgraph_msgs/Clock, published by a lockstep plant
DIAGNOSTICS = "/diagnostics"  # diagnostic_msgs/DiagnosticArray, one status per node

# The loop's topics (relative names) and their types.
TOPIC_TYPES = {
    DISPLACEMENT: "sensor_msgs/msg/JointState",
    REFERENCE: "trajectory_msgs/msg/JointTrajectory",
    VOLTAGE_COMMAND: "std_msgs/msg/Float64",
    CONTROLLER_STATE: "sensor_msgs/msg/JointState",
}
LOOP_TOPICS = tuple(TOPIC_TYPES)
RECORDED_TOPICS = (*LOOP_TOPICS, VOLTAGE_COMMANDS)  # what a recorder takes by default
PER_SAMPLE_TOPICS = (DISPLACEMENT, VOLTAGE_COMMAND, CONTROLLER_STATE)  # one message a sample

# controller_state's name[] (position[i] is the value of name[i]).
STATE_FIELDS = (
    "reference",
    "reference_velocity",
    "reference_acceleration",
    "displacement",
    "velocity",
    "error",
    "command",
    "integrator",
    "z1",
    "z2",
    "ke_hat",
    "theta0_hat",
    "theta1_hat",
    "theta2_hat",
    "theta3_hat",
    "adaptive",
)

# History depth of the 1 kHz publishers on the wall clock: the slack a slow subscriber (a
# recorder, a plotter) has before reliable delivery overwrites what it has not acknowledged:
# 100 ms, as Fast DDS walks a writer's whole history on each acknowledgement and a deeper one
# delays publishing (docs/performance.md). In lockstep they keep all (ros.messages.stream_history);
# STREAM_DEPTH is the depth of the other lockstep streams and of a wall-clock recorder.
STREAM_DEPTH = 1000
REALTIME_STREAM_DEPTH = 100
INPUT_DEPTH = 10  # subscriptions of the real-time inputs
