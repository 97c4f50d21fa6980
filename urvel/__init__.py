"""urvel: task-space velocity control of Universal Robots arms, offline, with MCAP and Rerun recordings."""

__version__ = "0.1.0"
