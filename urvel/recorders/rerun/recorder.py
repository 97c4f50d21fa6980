"""run.rrd, written column-wise, one chunk at a time (what it holds: docs/outputs.md).

Per chunk: one time-indexed ``Transform3D`` column per moving joint (parent link → child link, from
``urvel.robots.chain``), the tool pose in the base frame and the error arrow, at 100 Hz of sim time; the
translational manipulability ellipsoid at the tool (at 50 Hz); and every plotted series
(``layout.series_values``) at every step. The 3D scene at 100 Hz looks the same in the viewer and costs
half the writer's time (make bench); run.mcap keeps every step's /tf.
Everything that changes in time goes through ``send_columns``; nothing is kept across chunks but a few
cached Arrow string columns, so memory stays flat however long the run. The SDK writes the file
through a FIFO (``recorders/pipe.py``), so that a full disk is an OSError here, not a hang in the SDK.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

from urvel.atomic import commit, discard, temp_path
from urvel.plan import Plan
from urvel.recorders.pipe import PipedFile
from urvel.recorders.rerun import layout
from urvel.recorders.rerun.scene import log_events, log_scene, reach_m
from urvel.robots.chain import chain_of
from urvel.rotations import quat_wxyz_from_matrices, xyzw_from_wxyz
from urvel.streams import Chunk, Final, concat

ELLIPSOID_SCALE_M = 0.15  # ellipsoid half-size per singular value of J_p [m per (m/s)/(rad/s)]
SEND_STEPS = 10000  # samples per send_columns batch (see RerunRecorder.write)
ELLIPSOID_PERIOD_S = 0.02  # the ellipsoid is drawn at 50 Hz of sim time (its eigh costs ~2 µs a sample)
TRANSFORM_PERIOD_S = (
    0.01  # the robot, the tool and the error arrow at 100 Hz of sim time (a step, if dt is longer)
)


def recording_id(plan: Plan) -> str:
    """``<scenario name>-<16 hex digits of sha256(resolved scenario)>``.

    The same scenario gives the same id (reproducible runs); sweep variants differ in their resolved
    scenario, so each gets its own.
    """
    digest = hashlib.sha256(plan.scenario_yaml.encode()).hexdigest()[:16]
    return f"{plan.name}-{digest}"


class RerunRecorder:
    """Writes ``path`` (a .rrd) under a temp name, chunk by chunk; ``close`` renames it.

    ``viewer_url``: also stream to the Rerun viewer there (``rerun+http://HOST:PORT/proxy``), each chunk
    as it comes (a live session), instead of in batches of ``SEND_STEPS``.
    """

    def __init__(self, plan: Plan, path: Path, viewer_url: str | None = None):
        self.plan, self.path, self.tmp = plan, Path(path), temp_path(Path(path))
        self.base = plan.robot.base_frame
        self.chain = chain_of(plan.robot.model)
        self.ellipsoid_every = max(1, round(ELLIPSOID_PERIOD_S / plan.dt_s))
        self.transform_every = max(1, round(TRANSFORM_PERIOD_S / plan.dt_s))
        self._frame_columns: dict[tuple[str, int], pa.Array] = {}
        self._pending: list[Chunk] = []  # chunks not yet sent (see write)
        self._pending_steps = 0
        self.send_steps = SEND_STEPS if viewer_url is None else 1
        self.rec = rr.RecordingStream(layout.APPLICATION_ID, recording_id=recording_id(plan))
        self._pipe = PipedFile(self.tmp)  # the SDK writes through it: see urvel/recorders/pipe.py
        blueprint = layout.blueprint(plan, reach_m(self.chain))
        if viewer_url is None:
            self.rec.save(self._pipe.fifo, default_blueprint=blueprint)
        else:
            sinks = (rr.FileSink(self._pipe.fifo), rr.GrpcSink(viewer_url))
            self.rec.set_sinks(*sinks, default_blueprint=blueprint)
        self.rec.send_recording_name(plan.name)
        log_scene(self.rec, plan, self.chain)

    def write(self, c: Chunk) -> None:
        """Buffer chunks up to SEND_STEPS samples, then send them: each send_columns call costs about
        0.3 ms whatever its length, and a write sends some 20 of them (5 µs a step at 1000-step chunks,
        under 1 µs at 5000, measured); each SDK chunk also carries its schema through the file sink, so
        10 000 cost the child writer 1–2 µs a step less than 5000 (make bench; memory: 10 000 steps are
        about 7 MB)."""
        self._pipe.check()  # a failed write (full disk) stops the run now, not at close
        self._pending.append(c)
        self._pending_steps += len(c)
        if self._pending_steps >= self.send_steps:
            self._send_pending()

    def _send_pending(self) -> None:
        if self._pending:
            self._send(self._pending[0] if len(self._pending) == 1 else concat(self._pending))
        self._pending, self._pending_steps = [], 0

    def _send(self, c: Chunk) -> None:
        send, tool_xyz = self.rec.send_columns, c.tool_xyzquat[:, :3]
        shown = np.flatnonzero(c.step % self.transform_every == 0)
        if shown.size:
            self._send_scene(c, shown)
        every = np.flatnonzero(c.step % self.ellipsoid_every == 0)
        if every.size:
            axes, sigma = manipulability_ellipsoid(c.J[every])
            columns = rr.Ellipsoids3D.columns(
                centers=tool_xyz[every],
                quaternions=xyzw_from_wxyz(axes),
                half_sizes=ELLIPSOID_SCALE_M * sigma,
            )
            send(layout.ELLIPSOID, layout.time_columns(c.step[every], c.t_ns[every]), columns)

        idx = layout.time_columns(c.step, c.t_ns)
        for path, values in layout.series_values(c).items():
            send(path, idx, rr.Scalars.columns(scalars=values))

    def _send_scene(self, c: Chunk, rows: np.ndarray) -> None:
        """The joints' transforms, the tool pose and the error arrow at the samples ``rows``."""
        send, frames, n = self.rec.send_columns, self._frame_column, len(rows)
        idx = layout.time_columns(c.step[rows], c.t_ns[rows])
        xyz, quat = self.chain.parent_from_child(c.q[rows])
        quat_xyzw = xyzw_from_wxyz(quat)
        for i, j in enumerate(self.chain.moving):
            columns = rr.Transform3D.columns(
                translation=xyz[:, i],
                quaternion=quat_xyzw[:, i],
                parent_frame=frames(j.parent, n),
                child_frame=frames(j.child, n),
            )
            send(layout.joint_entity(j.name), idx, columns)
        tool = c.tool_xyzquat[rows]
        tool_xyz, tool_xyzw = tool[:, :3], tool[:, 3:]  # XYZQUAT: Rerun's order already
        send(
            layout.TOOL,
            idx,
            rr.Transform3D.columns(
                translation=tool_xyz, quaternion=tool_xyzw, parent_frame=frames(self.base, n)
            ),
        )
        vectors = layout.error_vectors(c)[rows]
        send(layout.ERROR_VECTOR, idx, rr.Arrows3D.columns(origins=tool_xyz, vectors=vectors))

    def _frame_column(self, frame: str, n: int) -> pa.Array:
        """A frame name repeated n times, as one Arrow array, built once (from a list it costs 0.15 µs a row).

        Each Transform3D row carries its frame names: logged once as static instead, the joints did not
        animate in the 0.41 viewer.
        """
        key = (frame, n)
        if key not in self._frame_columns:
            self._frame_columns[key] = pa.array([frame] * n, type=pa.utf8())
        return self._frame_columns[key]

    def close(self, final: Final | None) -> None:
        """Flush, close the file and move it to its final name (an interrupted run's file is valid too)."""
        self._send_pending()
        log_events(self.rec, self.plan)
        self.rec.flush()
        self.rec.disconnect()
        self._pipe.close()  # raises the OSError of a failed write (a full disk)
        commit(self.tmp, self.path)

    def abort(self) -> None:
        self.rec.disconnect()
        self._pipe.abort()
        discard(self.tmp)


def manipulability_ellipsoid(J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Axes and half-sizes of the translational manipulability ellipsoid, for every row of J.

    J: (n, 6, nv), rows [v; ω]. The ellipsoid {J_p q̇ : ‖q̇‖ ≤ 1} has the left singular vectors of J_p as
    its axes and the singular values σ as its half-sizes; they are computed here as the eigenvectors of
    J_p J_pᵀ and √eig (the same numbers, at half the cost of a batched SVD).
    Returns base_from_axes quaternions (n, 4) [w, x, y, z] of the right-handed axes, and σ (n, 3)
    [m/s per rad/s], ascending.
    """
    Jp = J[:, :3, :]
    eigval, U = np.linalg.eigh(Jp @ np.swapaxes(Jp, 1, 2))
    U[np.linalg.det(U) < 0, :, 2] *= -1.0  # a rotation, not a reflection
    return quat_wxyz_from_matrices(U), np.sqrt(np.clip(eigval, 0.0, None))
