"""lockstep_loop: the ``loop`` composition (nodes/loop.py) in lockstep only. The plant needs
``clock_mode: lockstep`` and the others ``use_sim_time: true``, else it exits with an error."""

from __future__ import annotations

from piezo_control.ros.nodes.loop import lockstep_main as main

__all__ = ["main"]

if __name__ == "__main__":
    raise SystemExit(main())
