"""`urvel live` as a process: Ctrl-C ends the session and still writes a replayable folder; bad options
are one line, exit 2, and nothing is written."""

from __future__ import annotations

import json
import re
import signal
import time
from pathlib import Path

import pytest
from helpers import urvel

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = ROOT / "configs" / "exercise_5_4.yaml"


def test_ctrl_c_ends_the_session_and_writes_its_folder(tmp_path):
    """SIGINT: exit 0, a complete folder whose scenario lasts the steps reached."""
    out = tmp_path / "live"
    proc = urvel("live", str(EXERCISE), "--port", "0", "--speed", "2", "--no-mcap", "--no-rrd", "-q",
                 "--out", str(out), cwd=tmp_path)  # fmt: skip
    try:
        assert proc.stdout is not None
        line = proc.stdout.readline()
        assert re.fullmatch(r"dashboard: http://127\.0\.0\.1:\d+\n", line), line
        time.sleep(2.0)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] and summary["steps"] > 0
    assert f"duration: {summary['steps'] * 0.002}" in (out / "scenario.yaml").read_text()
    assert "the page is the schedule" in err  # the exercise's own schedule is left out, and it says so


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--speed", "1000", "--speed: 1000 is outside"),
        ("--speed", "fast", "--speed: expected a number or 'max'"),
        ("--duration", "0.0001", "--duration: 0.0001 s is 0 steps"),
        ("--set", "controller.lambda=-1", "controller.lambda"),
    ],
)
def test_a_bad_option_is_one_line_and_writes_nothing(tmp_path, option, value, message):
    """Exit 2, one `error:` line naming the option, no page served, no folder."""
    out = tmp_path / "live"
    proc = urvel("live", str(EXERCISE), "--port", "0", option, value, "--out", str(out), cwd=tmp_path)
    stdout, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert err.count("\n") == 1 and err.startswith("error: ") and message in err, err
    assert "dashboard:" not in stdout and not out.exists()
