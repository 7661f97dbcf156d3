"""rosbag2 bags (MCAP storage) without rclpy.

cdr: the CDR wire format, its rules once, and the loop's messages packed and parsed by them;
layout: the numbers of a whole topic of one message layout at once, as numpy;
definitions: the message definitions a bag stores; mcap_file and background_file: the MCAP file
and the thread that writes it; writer: ``BagWriter`` and metadata.yaml; reader: a bag's
messages, and the loop's topics as numpy columns; repair: bags left by a killed writer; runs: an
offline ``Run`` as a bag and back; config: the recorder node's parameters.

The names of ``__all__`` are imported on first use (PEP 562, :mod:`piezo_control.lazy_exports`):
the nodes import :mod:`.cdr` through this package, and it must not load mcap, yaml, rosbags or
the offline loop for them.
``repair`` names the module here; its function is ``bags.repair.repair``.
"""

from __future__ import annotations

from piezo_control.lazy_exports import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "background_file": ("BackgroundFile", "replace_text"),
    "cdr": ("COUNT", "CdrError", "CommandForecastWriter", "Cursor", "JointStateWriter",
            "LITTLE_ENDIAN", "NS_PER_S", "PRIMITIVES", "SIZES", "TIME_FIELDS",
            "TrajectoryPointWriter", "pack_float64", "parse_clock", "parse_command_forecast",
            "parse_displacement", "parse_float64", "parse_joint_state", "parse_stamp",
            "parse_trajectory_point", "time_fields", "time_ns"),
    "config": ("RECORDER_PARAMS", "RecorderConfig"),
    "definitions": ("full_name", "message_definition"),
    "layout": ("CdrLayout", "FieldPath", "cdr_layout", "fixed_layout", "time_values"),
    "mcap_file": ("McapFile",),
    "reader": ("decode_each", "decode_topic", "load_run", "read_bag"),
    "repair": ("intact_records", "is_complete", "unfinished_mcap"),
    "runs": ("read_run", "write_run"),
    "writer": ("BagWriter", "METADATA_FILE", "format_qos"),
}, globals())
