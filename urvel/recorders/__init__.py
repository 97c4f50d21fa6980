"""Recorders consume a run's Chunks and write one file each. They know the robot, not the control law."""
