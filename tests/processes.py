"""Helpers for the fault tests: waiting on real processes, finding their children, checking files."""

from __future__ import annotations

import os
import resource
import signal
import time
from collections.abc import Callable
from pathlib import Path

from helpers import rerun_cli
from rosbags.highlevel import AnyReader

RUN_FILES = ["run.mcap", "run.rrd", "scenario.yaml", "series.npz", "summary.json"]
TINY_RUN = """\
name: tiny
robot: {model: ur3e, joint_velocity_limit: 0.7}
simulation: {dt: 0.002, duration: 2.0, initial: [0, -pi/2, pi/2, -pi/2, -pi/2, 0]}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
"""


def wait_for(condition: Callable[[], object], timeout_s: float = 120.0, what: str = "a condition") -> object:
    """Poll ``condition`` until it returns something true; fail after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError(f"timed out after {timeout_s} s waiting for {what}")


def children(pid: int) -> list[int]:
    """The live child processes of ``pid``, read from /proc (no psutil)."""
    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def file_size_limit(limit_bytes: int) -> Callable[[], None]:
    """A preexec_fn: files can grow to ``limit_bytes`` only, and a write past it fails with EFBIG
    (SIGXFSZ ignored), as on a full disk."""

    def preexec() -> None:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    return preexec


def rrd_verified(path: Path, home: Path) -> bool:
    """`rerun rrd verify` finds no error (it exits 0 either way, so its report is read)."""
    done = rerun_cli("rrd", "verify", str(path), home=home)
    return done.returncode == 0 and "verified without error" in done.stderr and "Error" not in done.stderr


def mcap_joint_states(path: Path, home: Path) -> int:
    """`rerun mcap check` passes, and rosbags reads the file: its number of /joint_states messages."""
    assert rerun_cli("mcap", "check", str(path), home=home).returncode == 0
    with AnyReader([path]) as reader:
        return sum(c.msgcount for c in reader.connections if c.topic == "/joint_states")


def hidden_entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))
