"""run.rrd, the Rerun recording: ``layout`` (entities, series, blueprint), ``scene`` (what is logged
once), ``recorder`` (the per-chunk writer)."""

from urvel.recorders.rerun.recorder import RerunRecorder, recording_id, view

__all__ = ["RerunRecorder", "recording_id", "view"]
