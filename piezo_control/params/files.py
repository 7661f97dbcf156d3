"""The package's parameter files (config/*.yaml), found without ROS: from the source tree, an
installed share/piezo_control/, or the ament index when there is one."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

PACKAGE = "piezo_control"


def config_file(name: str) -> Path:
    """A file of config/, from the source tree or from an installed share/piezo_control/.

    Parameters
    ----------
    name : str
        The file's name in config/, e.g. ``"px300_demo.yaml"``.

    Returns
    -------
    pathlib.Path
        The first that exists of the source tree's, ``sys.prefix``'s and the ament index's.

    Raises
    ------
    FileNotFoundError
        None of them has it; the message lists where it looked.
    """
    candidates = [Path(__file__).resolve().parents[2] / "config" / name,
                  Path(sys.prefix) / "share" / PACKAGE / "config" / name]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory(PACKAGE)) / "config" / name)
    except (ImportError, LookupError, OSError):
        pass  # no ament index (AMENT_PREFIX_PATH unset): a pip install without ROS
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(f"config file {name!r} not found in {[str(c) for c in candidates]}")


def config_parameters(name: str, node: str) -> dict[str, Any]:
    """The parameters config file ``name`` gives node ``node`` (its ``/**/NODE`` section).

    Parameters
    ----------
    name : str
        The file's name in config/ (:func:`config_file`).
    node : str
        The node's name, e.g. ``"controller"``.

    Returns
    -------
    dict of str to value
        The section's ``ros__parameters``, by parameter name, in the file's units (SI).
    """
    import yaml

    return dict(yaml.safe_load(config_file(name).read_text())[f"/**/{node}"]["ros__parameters"])


def params_files(argv: list[str]) -> list[str]:
    """The files named by ``--params-file`` in the --ros-args sections of ``argv``.

    Parameters
    ----------
    argv : list of str
        A command line, e.g. ``sys.argv``.

    Returns
    -------
    list of str
        The paths, in the order given.
    """
    files, in_ros_args = [], False
    for k, token in enumerate(argv):
        if token == "--ros-args":
            in_ros_args = True
        elif token == "--":
            in_ros_args = False
        elif in_ros_args and token == "--params-file" and k + 1 < len(argv):
            files.append(argv[k + 1])
    return files


def check_params_file(path: str) -> None:
    """Raise ValueError, naming ``path`` and what is wrong, unless it is a file of YAML whose
    every value sits under some node's ``ros__parameters`` (what rcl would refuse, said before
    rcl refuses it in a traceback). An empty file is accepted, as rcl accepts it.

    Parameters
    ----------
    path : str
        The parameters file.

    Raises
    ------
    ValueError
        It cannot be read, is not YAML, or holds a value outside any ``ros__parameters``.
    """
    import yaml

    try:
        text = Path(path).read_text()
    except OSError as error:
        raise ValueError(f"params file {path}: {error.strerror or error}") from None
    try:
        content = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(error, "problem", None) or str(error).splitlines()[0]
        raise ValueError(f"params file {path}: not valid YAML{where}: {problem}") from None
    if content is None:
        return
    if not isinstance(content, dict):
        raise ValueError(f"params file {path}: a mapping of node names to ros__parameters"
                         f" expected, not a {type(content).__name__}")
    _check_nodes(path, content, "")


def _check_nodes(path: str, section: dict[Any, Any], where: str) -> None:
    for key, value in section.items():
        if key == "ros__parameters":
            if not isinstance(value, dict):
                raise ValueError(f"params file {path}: {where}ros__parameters is not a mapping")
        elif isinstance(value, dict):
            _check_nodes(path, value, f"{where}{key}/")
        else:
            raise ValueError(f"params file {path}: {where}{key} is a value outside any node's"
                             " ros__parameters (NODE: {ros__parameters: {NAME: VALUE}})")
