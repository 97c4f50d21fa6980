"""Helpers shared by the tests that call real, independent tools."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def rerun_cli(*args: str, home: Path) -> subprocess.CompletedProcess:
    """The `rerun` CLI of this environment, with its config and analytics kept in a temp folder."""
    env = {**os.environ, "XDG_CONFIG_HOME": str(home / "config"), "XDG_DATA_HOME": str(home / "data")}
    run = [sys.executable, "-m", "rerun_cli"]
    subprocess.run([*run, "analytics", "disable"], env=env, capture_output=True, timeout=60)
    return subprocess.run([*run, *args], env=env, capture_output=True, text=True, timeout=300)


def urvel(*args: str, cwd: Path, **kwargs) -> subprocess.Popen:
    """Start `urvel` as a user would, in its own process."""
    exe = Path(sys.executable).with_name("urvel")
    return subprocess.Popen(
        [str(exe), *args], cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs
    )


def invoke(*args: str, cwd: Path):
    """Run the urvel CLI in this process (typer's CliRunner) with ``cwd`` as the working folder."""
    from typer.testing import CliRunner

    from urvel.cli import app

    old = Path.cwd()
    os.chdir(cwd)
    try:
        return CliRunner().invoke(app, list(args))
    finally:
        os.chdir(old)
