"""Moved to urvel.robots.urdf_model (Pinocchio from URDF text) and urvel.robots.urdf_text. Kept for old imports."""

from urvel.errors import UrdfModelError  # noqa: F401
from urvel.robots.urdf_model import as_revolute, captured_fd2, model_from_urdf  # noqa: F401
from urvel.robots.urdf_text import urdf_with_limits  # noqa: F401
