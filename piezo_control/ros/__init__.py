"""The ROS 2 shell over the core: nodes that convert messages and call the core's runtimes.

- :mod:`.nodes`: the executables (plant, controller, reference_generator, recorder,
  excitation, loop, lockstep_loop) and their node classes;
- :mod:`.executor`: every node's executor, loops (:class:`DeadlineLoop`, its stop flag) and
  main; :mod:`.lockstep`: the plant's loop on sim time; :mod:`.realtime`: SCHED_FIFO, idle
  CPUs kept polling, plant and controller on one CPU; :mod:`.transport`: Fast DDS over UDP;
- :mod:`.parameters`: ROS parameters of the core's Configs; :mod:`.parameter_requests`: their
  services, answered between two samples by the executor (:class:`ServingExecutor`);
- :mod:`.intra_process`: a composition's hand-over of the per-sample topics in memory
  (:class:`Hub`); :mod:`.messages`: per-sample messages read by the CDR codec;
  :mod:`.diagnostics`: a node's health on /diagnostics; :mod:`.timing_probe`: the plant's
  timing record for `piezo bench loop`;
- :mod:`.client`: a client of the nodes' services; :mod:`.processes`: nodes as processes;
  :mod:`.session`, :mod:`.run`, :mod:`.reproduction`: scenarios through the running nodes;
- :mod:`.rclpy_adapter`: what the package needs of rclpy beyond its public API, all of it.

State lives in a node, an executor (the parameter requests and when they were last looked at)
or a composition (its hub); no module holds any. The names of ``__all__`` are imported from
their modules on first use (PEP 562, :mod:`piezo_control.lazy_exports`), so a node loads only
what it uses (the recorder needs mcap, a session the offline loop); each executable's ``main``
keeps its module's name.
"""

from __future__ import annotations

from piezo_control.lazy_exports import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "client": ("RosClient", "from_parameter_value", "to_parameter_value"),
    "diagnostics": ("DiagnosticsPublisher",),
    "executor": ("DeadlineLoop", "PiezoNode", "StopFlag"),
    "intra_process": ("DdsPublisher", "Hub", "InProcessPublisher", "InProcessSubscription",
                      "Publishing", "Subscribed"),
    "lockstep": ("EpisodeSummary", "LockstepLoop"),
    "messages": ("read_raw", "stream_depth"),
    "parameter_requests": ("ParameterRequests", "ServingExecutor"),
    "parameters": ("accept_parameter_sets", "check_launch_values", "declare_parameters",
                   "descriptor", "sim_time_descriptor"),
    "processes": ("node_command", "running", "start_node", "stop", "write_params_file"),
    "rclpy_adapter": ("HostedParameterServices", "launch_values", "request_taker"),
    "realtime": ("at_realtime_priority", "every_thread", "hold_cpus_awake", "on_deadlines",
                 "reduce_timer_slack", "release_realtime_priority", "set_realtime_priority",
                 "share_loop_cpu"),
    "reproduction": ("NodeRunner",),
    "run": ("realtime_parameters", "run_nodes"),
    "session": ("LockstepSession", "controller_parameters", "node_parameters", "parse_counts",
                "plant_parameters", "plant_run_parameters", "reference_parameters", "typed"),
    "timing_probe": ("TimingProbe",),
    "transport": ("use_own_transport",),
}, globals())
