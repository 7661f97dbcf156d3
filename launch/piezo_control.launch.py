"""One axis: plant, reference_generator and controller with parameter files and a namespace.

    ros2 launch piezo_control piezo_control.launch.py namespace:=x params_file:=/path/gains.yaml
    ros2 launch piezo_control piezo_control.launch.py params_file:="[$demo, $overlay]"

``params_file`` is one file or a YAML list of files, each over the ones before it (as several
``--params-file`` of ``ros2 run``). ``loop_cpu:=auto`` (or a CPU number) runs plant and
controller on one CPU (PIEZO_LOOP_CPU, README); give each axis its own: ``namespace:=x
loop_cpu:=1``, ``namespace:=y loop_cpu:=2``.

``managed:=true`` starts plant and controller as managed (lifecycle) nodes (plant_managed,
controller_managed) and, with ``autostart:=true`` (the default), configures and activates each
as it comes up; ``ros2 lifecycle set /controller deactivate`` is then a safe stop (0 V held),
and ``activate`` resumes. ``autostart:=false`` leaves them unconfigured.
"""

import os

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchContext, LaunchDescription
from launch.action import Action
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.events import matches_action
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import LifecycleNode, Node
from launch_ros.event_handlers import OnStateTransition
from launch_ros.events.lifecycle import ChangeState
from lifecycle_msgs.msg import Transition

EXECUTABLES = ("plant", "reference_generator", "controller")
MANAGED = {"plant": "plant_managed", "controller": "controller_managed"}  # managed:=true
DEFAULTS = {"managed": "false", "autostart": "true"}


def params_files(value: str) -> list[str]:
    """The parameter files of ``params_file``: one path, or a YAML list of paths.

    Parameters
    ----------
    value : str
        The launch argument's value.

    Returns
    -------
    list of str
        The files, each to load over the ones before it.
    """
    listed = yaml.safe_load(value) if value.lstrip().startswith("[") else None
    return [str(path) for path in listed] if isinstance(listed, list) else [value]


def is_true(context: LaunchContext, argument: str) -> bool:
    """A boolean launch argument, as launch's own conditions read one."""
    value = LaunchConfiguration(argument, default=DEFAULTS[argument]).perform(context)
    value = value.strip().lower()
    if value not in ("true", "false", "1", "0"):
        raise ValueError(f"{argument}:={value!r}: takes true or false")
    return value in ("true", "1")


def axis_nodes(context: LaunchContext) -> list[Action]:
    """The three nodes, given every file of ``params_file`` in order; with ``managed:=true``
    plant and controller managed, and with ``autostart:=true`` configured and activated."""
    files = params_files(LaunchConfiguration("params_file").perform(context))
    managed = is_true(context, "managed")
    options = {"package": "piezo_control", "namespace": LaunchConfiguration("namespace"),
               "parameters": files, "output": "screen", "emulate_tty": True,
               "additional_env": {"PIEZO_LOOP_CPU": LaunchConfiguration("loop_cpu")}}
    actions: list[Action] = []
    for name in EXECUTABLES:
        if not (managed and name in MANAGED):
            actions.append(Node(executable=name, name=name, **options))
            continue
        node = LifecycleNode(executable=MANAGED[name], name=name, **options)
        actions.append(node)
        if is_true(context, "autostart"):
            actions += autostarted(node)
    return actions


def autostarted(node: LifecycleNode) -> list[Action]:
    """Configure ``node`` once it runs, and activate it once configured: on the configuring ->
    inactive transition only, so a later deactivate (active -> inactive) stays inactive."""
    def change(transition: int) -> EmitEvent:
        return EmitEvent(event=ChangeState(lifecycle_node_matcher=matches_action(node),
                                           transition_id=transition))

    return [RegisterEventHandler(OnStateTransition(
                target_lifecycle_node=node, start_state="configuring", goal_state="inactive",
                entities=[change(Transition.TRANSITION_ACTIVATE)])),
            change(Transition.TRANSITION_CONFIGURE)]


def generate_launch_description() -> LaunchDescription:
    default_params = os.path.join(
        get_package_share_directory("piezo_control"), "config", "px300_demo.yaml"
    )
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="ROS parameter file for the three nodes, or a YAML list"
                                          " of files, each over the ones before it:"
                                          ' params_file:="[demo.yaml, overlay.yaml]"'),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of this axis, e.g. x"),
        DeclareLaunchArgument("loop_cpu", default_value="",
                              description="plant and controller on this CPU: auto (the last),"
                                          " a number, or empty for any"),
        DeclareLaunchArgument("managed", default_value=DEFAULTS["managed"],
                              description="plant and controller as managed (lifecycle) nodes:"
                                          " true or false"),
        DeclareLaunchArgument("autostart", default_value=DEFAULTS["autostart"],
                              description="with managed:=true, configure and activate them as"
                                          " they start: true or false"),
        OpaqueFunction(function=axis_nodes),
    ])
