"""run.mcap, the ROS 2 recording: ``topics`` (what it holds, one entry per topic), ``recorder`` (the
per-chunk writer), ``cdr`` and ``msgdefs`` (the ROS 2 encoding), ``container`` (the MCAP file)."""

from urvel.recorders.mcap.recorder import McapRecorder

__all__ = ["McapRecorder"]
