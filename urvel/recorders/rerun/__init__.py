"""run.rrd, the Rerun recording: ``layout`` (entities, series, blueprint), ``scene`` (what is logged
once), ``recorder`` (the per-chunk writer), ``viewer`` (``urvel view``)."""

from urvel.recorders.rerun.recorder import RerunRecorder, recording_id
from urvel.recorders.rerun.viewer import view

__all__ = ["RerunRecorder", "recording_id", "view"]
