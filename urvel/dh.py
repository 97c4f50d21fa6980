"""Moved to urvel.robots (registry: the DH tables and names; dh: the Pinocchio chain). Kept for old imports."""

from urvel.robots.dh import build_dh_model  # noqa: F401
from urvel.robots.registry import BASE_JOINT, DH, DH_ALPHA_RAD, TOOL_JOINT, JOINT_NAMES, LINK_NAMES, POSITION_LIMIT_RAD  # noqa: F401
