"""One axis: plant, reference_generator and controller with a parameter file and a namespace.

    ros2 launch piezo_control piezo_control.launch.py namespace:=x params_file:=/path/gains.yaml

``loop_cpu:=auto`` (or a CPU number) runs plant and controller on one CPU (PIEZO_LOOP_CPU,
README); give each axis its own: ``namespace:=x loop_cpu:=1``, ``namespace:=y loop_cpu:=2``.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

EXECUTABLES = ("plant", "reference_generator", "controller")


def generate_launch_description() -> LaunchDescription:
    default_params = os.path.join(
        get_package_share_directory("piezo_control"), "config", "px300_demo.yaml"
    )
    params_file = LaunchConfiguration("params_file")
    namespace = LaunchConfiguration("namespace")
    loop_cpu = LaunchConfiguration("loop_cpu")
    return LaunchDescription([
        DeclareLaunchArgument("params_file", default_value=default_params,
                              description="ROS parameter file for the three nodes"),
        DeclareLaunchArgument("namespace", default_value="",
                              description="namespace of this axis, e.g. x"),
        DeclareLaunchArgument("loop_cpu", default_value="",
                              description="plant and controller on this CPU: auto (the last),"
                                          " a number, or empty for any"),
        *(Node(package="piezo_control", executable=name, name=name, namespace=namespace,
               parameters=[params_file], output="screen", emulate_tty=True,
               additional_env={"PIEZO_LOOP_CPU": loop_cpu})
          for name in EXECUTABLES),
    ])
