"""Moved to urvel.robots.urdf_text. Kept for old imports."""

from urvel.robots.urdf_text import dh_urdf, urdf_with_limits  # noqa: F401
