"""Message definitions as rosbag2 stores them in a bag: the ``ros2msg`` text of a type and all
it depends on, assembled as rosbag2's LocalMessageDefinitionSource does, from the installed .msg
files or, without the ROS message packages, from the copies here."""

from __future__ import annotations

import importlib.util
import re
import sys
from collections.abc import Iterator
from pathlib import Path

from piezo_control.bags import cdr

_NO_MESSAGE = frozenset(cdr.PRIMITIVES) | {"string"}  # field types that have no definition
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_DELIMITER = "=" * 80 + "\n"

# Used when the ROS message packages are not installed (comments stripped, fields as shipped).
_BUILTIN_DEFINITIONS = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/msg/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/msg/Float64": "float64 data\n",
    "sensor_msgs/msg/JointState": (
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n"),
    "trajectory_msgs/msg/JointTrajectory": (
        "std_msgs/Header header\n\nstring[] joint_names\n\nJointTrajectoryPoint[] points\n"),
    "trajectory_msgs/msg/JointTrajectoryPoint": (
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n\n"
        "builtin_interfaces/Duration time_from_start\n"),
    "diagnostic_msgs/msg/DiagnosticArray": (
        "std_msgs/Header header\nDiagnosticStatus[] status\n"),
    "diagnostic_msgs/msg/DiagnosticStatus": (
        "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\n\nbyte level\nstring name\n"
        "string message\nstring hardware_id\nKeyValue[] values\n"),
    "diagnostic_msgs/msg/KeyValue": "string key\nstring value\n",
}


def full_name(msgtype: str) -> str:
    """'pkg/Name' or 'pkg/msg/Name' -> 'pkg/msg/Name'.

    Parameters
    ----------
    msgtype : str
        A message type, either form.

    Returns
    -------
    str
        The ``pkg/msg/Name`` form.
    """
    parts = msgtype.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else msgtype


def _share_dirs(package: str) -> Iterator[Path]:
    """Where share/<package> may be: the ament index, this prefix, the module's install prefix."""
    try:
        from ament_index_python.packages import get_package_share_directory

        yield Path(get_package_share_directory(package))
    except (ImportError, LookupError, OSError):
        pass  # no ament index or AMENT_PREFIX_PATH unset (a pip install of the ROS wheels)
    yield Path(sys.prefix) / "share" / package
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin is not None:
        for parent in Path(spec.origin).resolve().parents:
            yield parent / "share" / package


def _definition_text(msgtype: str) -> str:
    package, namespace, name = full_name(msgtype).split("/")
    for share in _share_dirs(package):
        candidate = share / namespace / f"{name}.msg"
        if candidate.is_file():
            return candidate.read_text()
    try:
        return _BUILTIN_DEFINITIONS[full_name(msgtype)]
    except KeyError:
        raise LookupError(f"no .msg definition found for {msgtype}") from None


def message_definition(msgtype: str) -> str:
    """The complete ``ros2msg`` text of a type: its .msg, then each dependency once, depth first,
    each after a line of 80 '=' and 'MSG: pkg/Name', in the order rosbag2 writes them.

    Parameters
    ----------
    msgtype : str
        'pkg/Name' or 'pkg/msg/Name'.

    Returns
    -------
    str
        The definition a bag's schema holds.

    Raises
    ------
    LookupError
        No .msg file of the type or of a dependency, installed or among the copies here.
    """
    seen: set[str] = set()

    def append(name: str) -> str:
        text = _definition_text(name)
        package = name.split("/")[0]
        result = text
        for dependency in sorted(_dependencies(text, package)):
            if dependency not in seen:
                seen.add(dependency)
                result += "\n" + _DELIMITER + f"MSG: {dependency}\n" + append(dependency)
        return result

    return append(msgtype)


def _dependencies(text: str, package: str) -> set[str]:
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type not in _NO_MESSAGE:
            found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return found

