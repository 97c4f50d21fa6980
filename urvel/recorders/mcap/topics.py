"""Every topic of run.mcap, one entry each: adding a topic is one entry in TOPICS (see docs/outputs.md).

An entry gives the topic's name and ROS 2 type (a key of ``msgdefs.MSGDEFS``), whether it is latched, how
its message is encoded, and for a per-step topic which chunk values fill its slots:

- a latched topic is written once at t = 0: ``encode`` writes the whole message;
- a per-step topic has one message per step: ``encode`` writes a template (zeros where the values go,
  each such field a named slot of ``cdr.CdrWriter``), and ``fill`` returns, per slot, the (n, k) doubles
  of the chunk's n steps. Header stamps are the slot ``stamp``, filled by the recorder with t_k.

Channels are numbered, and per-step messages laid out, in the table's order. Poses and transforms are in
metres and ROS quaternion order [x, y, z, w]: Pinocchio's XYZQUAT (``tool_xyzquat``) already is.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from urvel.plan import Plan
from urvel.recorders.mcap.cdr import (
    CdrWriter,
    encode_float64,
    encode_float64_multi_array,
    encode_joint_state,
    encode_pose_stamped,
    encode_string,
    encode_tf_message,
    encode_twist_stamped,
)
from urvel.robots.chain import Chain, chain_of
from urvel.rotations import positive_w, xyzw_from_wxyz
from urvel.streams import Chunk


@dataclass(frozen=True)
class Scene:
    """What the topics read besides the chunk, built once per run."""

    plan: Plan
    chain: Chain  # the robot's links and joints, for /tf and /tf_static
    base: str  # the frame every pose is in (robot.base_frame)
    goal_pose: np.ndarray  # (G, 7) base_from_goal: x y z [m], qx qy qz qw with w ≥ 0

    @classmethod
    def of(cls, plan: Plan) -> Scene:
        # The controller's own goal quaternions, so /target_pose is exactly what it tracked.
        quat = xyzw_from_wxyz(positive_w(np.asarray(plan.goal_quat_wxyz, dtype=float).reshape(-1, 4)))
        goal_pose = np.concatenate([plan.base_from_goal[:, :3, 3], quat], axis=1)
        return cls(plan, chain_of(plan.robot.model), plan.robot.base_frame, goal_pose)


@dataclass(frozen=True)
class Topic:
    name: str
    type: str  # ROS 2 message type
    encode: Callable[[CdrWriter, Scene], None]  # the message (latched) or the per-step template
    fill: Callable[[Scene, Chunk], dict[str, np.ndarray]] | None = None  # slot → (n, k) [per step]
    latched: bool = False  # written once at t = 0, and offered as transient local

    def __post_init__(self) -> None:
        if self.latched != (self.fill is None):
            raise ValueError(f"{self.name}: a latched topic has no fill, a per-step one needs one")


def _tf_static(w: CdrWriter, s: Scene) -> None:
    """The fixed joints, then base → every target and singular frame."""
    fixed = s.chain.fixed
    at_zero = [j.parent_from_child_at_zero() for j in fixed]
    names = s.plan.goal_names
    parents = [j.parent for j in fixed] + [s.base] * len(names)
    children = [j.child for j in fixed] + list(names)
    xyz = np.array([xyz for xyz, _ in at_zero] + list(s.goal_pose[:, :3])).reshape(-1, 3)
    quat = np.array([xyzw_from_wxyz(q) for _, q in at_zero] + list(s.goal_pose[:, 3:])).reshape(-1, 4)
    encode_tf_message(w, 0, parents, children, xyz, quat)


def _tf_template(w: CdrWriter, s: Scene) -> None:
    moving = s.chain.moving
    J = len(moving)
    encode_tf_message(
        w, 0, [j.parent for j in moving], [j.child for j in moving], np.zeros((J, 3)), np.zeros((J, 4))
    )


def _tf(s: Scene, c: Chunk) -> dict[str, np.ndarray]:
    """Every moving joint's parent_from_child(q_k)."""
    xyz, quat = s.chain.parent_from_child(c.q)
    tf: np.ndarray = np.empty((*xyz.shape[:-1], 7))  # (n, J, 7): translation, then rotation in the ROS order
    tf[..., :3] = xyz
    xyzw_from_wxyz(quat, out=tf[..., 3:])
    return {f"transform{i}": tf[:, i] for i in range(tf.shape[1])}


def _array_template(width: Callable[[Scene], int]) -> Callable[[CdrWriter, Scene], None]:
    return lambda w, s: encode_float64_multi_array(w, np.zeros(width(s)))


def _twist_template(w: CdrWriter, s: Scene) -> None:
    encode_twist_stamped(w, 0, s.base, np.zeros(3), np.zeros(3))


def _pose_template(w: CdrWriter, s: Scene) -> None:
    encode_pose_stamped(w, 0, s.base, np.zeros(7))


def _joint_state_template(w: CdrWriter, s: Scene) -> None:
    encode_joint_state(w, 0, s.plan.robot.joint_names, np.zeros(s.plan.nv), np.zeros(s.plan.nv))


TOPICS: tuple[Topic, ...] = (
    Topic(
        "/robot_description",
        "std_msgs/msg/String",
        lambda w, s: encode_string(w, s.plan.robot_description),  # the URDF with the run's limits
        latched=True,
    ),
    Topic("/tf_static", "tf2_msgs/msg/TFMessage", _tf_static, latched=True),
    Topic(
        "/joint_states",
        "sensor_msgs/msg/JointState",
        _joint_state_template,
        lambda s, c: {"position": c.q, "velocity": c.qd},
    ),
    Topic("/tf", "tf2_msgs/msg/TFMessage", _tf_template, _tf),
    Topic(
        "/tool_pose", "geometry_msgs/msg/PoseStamped", _pose_template, lambda s, c: {"pose": c.tool_xyzquat}
    ),
    Topic(
        "/target_pose",
        "geometry_msgs/msg/PoseStamped",
        _pose_template,
        lambda s, c: {"pose": s.goal_pose[c.goal]},
    ),
    Topic(
        "/controller/error",
        "geometry_msgs/msg/TwistStamped",
        _twist_template,  # linear = e_pos [m], angular = e_ori [rad]
        lambda s, c: {"twist": np.concatenate([c.e_pos, c.e_ori], axis=1)},
    ),
    Topic(
        "/controller/command",
        "std_msgs/msg/Float64MultiArray",
        _array_template(lambda s: s.plan.nv),
        lambda s, c: {"data": c.u},  # before the velocity limit [rad/s]
    ),
    Topic(
        "/controller/manipulability",
        "std_msgs/msg/Float64MultiArray",
        _array_template(lambda s: 3),
        lambda s, c: {"data": np.stack([c.w, c.w_position, c.w_orientation], axis=1)},
    ),
    Topic(
        "/controller/singular_values",
        "std_msgs/msg/Float64MultiArray",
        _array_template(lambda s: min(6, s.plan.nv)),  # σ_1 ≥ … of the 6 × nv Jacobian
        lambda s, c: {"data": c.sigma},
    ),
    Topic(
        "/controller/damping",
        "std_msgs/msg/Float64",
        lambda w, s: encode_float64(w, 0.0),
        lambda s, c: {"data": c.lam[:, None]},
    ),
)
