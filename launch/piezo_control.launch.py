"""One axis: plant, reference_generator and controller with parameter files and a namespace.

    ros2 launch piezo_control piezo_control.launch.py namespace:=x params_file:=/path/gains.yaml
    ros2 launch piezo_control piezo_control.launch.py params_file:="[$demo, $overlay]"

``params_file`` is one file or a YAML list of files, each over the ones before it (as several
``--params-file`` of ``ros2 run``). ``loop_cpu:=auto`` (or a CPU number) runs plant and
controller on one CPU (PIEZO_LOOP_CPU, README); give each axis its own: ``namespace:=x
loop_cpu:=1``, ``namespace:=y loop_cpu:=2``.
"""

import os

import yaml
from ament_index_python.packages import get_package_share_directory
from launch import LaunchContext, LaunchDescription
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

EXECUTABLES = ("plant", "reference_generator", "controller")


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


def axis_nodes(context: LaunchContext) -> list[Node]:
    """The three nodes, given every file of ``params_file`` in order."""
    files = params_files(LaunchConfiguration("params_file").perform(context))
    loop_cpu = LaunchConfiguration("loop_cpu")
    return [Node(package="piezo_control", executable=name, name=name,
                 namespace=LaunchConfiguration("namespace"), parameters=files, output="screen",
                 emulate_tty=True, additional_env={"PIEZO_LOOP_CPU": loop_cpu})
            for name in EXECUTABLES]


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
        OpaqueFunction(function=axis_nodes),
    ])
