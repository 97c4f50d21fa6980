"""What the terminal shows a new user: units in every table header at 80 columns, the loop and total
times, the note on a target reached on another branch, angle warnings, `report -q`, and `view` failing
clearly without a display."""

from __future__ import annotations

import json
import os
import re
import textwrap
from pathlib import Path

import pytest
from helpers import urvel

ROOT = Path(__file__).resolve().parents[1]
EXERCISE = ROOT / "configs" / "exercise_5_4.yaml"
POSE = """
name: pose
robot: {{model: ur5}}
simulation: {{duration: 0.1}}
targets:
  t: {{position: [0.4, 0.1, 0.3], rotation: {{rpy: [{rpy}]}}}}
"""


def run80(*args: str, cwd: Path, env: dict | None = None) -> tuple[int, str, str]:
    """The CLI as a process, at 80 columns."""
    proc = urvel(*args, cwd=cwd, env={**os.environ, "COLUMNS": "80", **(env or {})})
    out, err = proc.communicate(timeout=300)
    return proc.returncode, out, err


@pytest.fixture(scope="module")
def exercise_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("exercise")
    code, out, err = run80("run", str(EXERCISE), "--no-mcap", "--no-rrd", "--out", "out", cwd=folder)
    assert code == 0, err
    return folder, out, json.loads((folder / "out" / "summary.json").read_text())


@pytest.mark.parametrize(
    "args, units",
    [
        (("check", str(EXERCISE)), ["position [m]", "rpy [rad]", "[m]"]),
        (("robots",), ["reach [m]", "[rad/s]", "limits [rad]"]),
    ],
)
def test_headers_keep_their_units_at_80_columns(tmp_path, args, units):
    """`check` and `robots` at 80 columns show every bracketed unit of their headers, no line wider."""
    code, out, _ = run80(*args, cwd=tmp_path)
    assert code == 0
    flat = " ".join(out.split())
    for unit in units:
        assert unit in flat or all(part in out for part in unit.split()), unit
    assert "[m]" in out and "[rad" in out
    assert max(len(line) for line in out.splitlines()) <= 80


def test_robots_label_the_reach(tmp_path):
    """`robots` gives the datasheet reach beside the link-length sum, and says the latter is an upper bound."""
    code, out, _ = run80("robots", cwd=tmp_path)
    assert code == 0
    assert re.search(r"ur3e\s.*0\.500 \(≤ 0\.765\)", out)
    assert "an upper bound" in " ".join(out.split())


def test_run_table_prints_loop_and_total_time(exercise_run):
    """The run table gives the loop time (as summary.json) and a total time, start-up included, that is longer."""
    _, out, summary = exercise_run
    loop = re.search(r"loop time\s+([\d.]+) s", out)
    total = re.search(r"total time\s+([\d.]+) s \(start-up included\)", out)
    assert loop and total, out
    assert float(loop[1]) == pytest.approx(summary["wall_time_s"], abs=0.006)
    assert float(total[1]) > float(loop[1])


def test_run_table_notes_the_other_branch(exercise_run):
    """After the reset, target_1 is reached with other joints than its own: the run table says so."""
    _, out, summary = exercise_run
    assert summary["segments"][-1]["target"] == "target_1" and summary["segments"][-1]["reached_s"]
    flat = " ".join(out.split())
    assert "target_1 *" in out
    assert "* target_1: its pose is reached with other joint angles than its joints" in flat
    assert "(another inverse-kinematics branch)" in flat


def test_no_branch_note_on_the_targets_own_joints(tmp_path):
    """A run that starts on its joints target and stays there gets no branch note."""
    (tmp_path / "s.yaml").write_text(
        textwrap.dedent("""
        name: home
        simulation: {duration: 0.1, initial: t}
        targets:
          t: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
        """)
    )
    code, out, err = run80("run", "s.yaml", "--no-mcap", "--no-rrd", cwd=tmp_path)
    assert code == 0, err
    assert "t *" not in out and "inverse-kinematics branch" not in out


def test_angle_beyond_a_turn_is_warned_and_the_run_goes_on(tmp_path):
    """rpy [7.0, 0, 0] (7 rad, likely degrees): one warning line on stderr naming the key, exit 0, a run."""
    (tmp_path / "s.yaml").write_text(POSE.format(rpy="7.0, 0, pi/2"))
    code, _, err = run80("run", "s.yaml", "-q", "--no-mcap", "--no-rrd", "--out", "out", cwd=tmp_path)
    assert code == 0
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("warning: s.yaml: targets.t.rotation.rpy.0: 7 rad")
    assert "7deg" in lines[0] and (tmp_path / "out" / "summary.json").is_file()


def test_angles_within_a_turn_are_not_warned(tmp_path):
    """rpy [pi, 0, -2*pi] is within 2π: nothing on stderr."""
    (tmp_path / "s.yaml").write_text(POSE.format(rpy="pi, 0, -2*pi"))
    code, _, err = run80("run", "s.yaml", "-q", "--no-mcap", "--no-rrd", "--out", "out", cwd=tmp_path)
    assert code == 0 and err == ""


def test_angle_beyond_the_bound_suggests_degrees(tmp_path):
    """rpy [180, 0, 0] is refused (exit 2, one line) with the hint to write 180deg."""
    (tmp_path / "s.yaml").write_text(POSE.format(rpy="180, 0, 0"))
    code, _, err = run80("run", "s.yaml", "-q", "--no-mcap", "--no-rrd", "--out", "out", cwd=tmp_path)
    assert code == 2
    assert (
        err
        == "error: s.yaml: targets.t.rotation.rpy.0: 180 rad is beyond ±100 rad (for degrees, write 180deg)\n"
    )
    assert not (tmp_path / "out").exists()


def test_report_quiet_prints_nothing_and_writes(exercise_run):
    """`urvel report -q` rebuilds report.md without printing the table."""
    folder, _, _ = exercise_run
    (folder / "out" / "report.md").unlink(missing_ok=True)
    code, out, err = run80("report", "-q", "out", cwd=folder)
    assert code == 0, err
    assert out == "" and (folder / "out" / "report.md").is_file()


def test_view_without_display_fails_with_a_hint(tmp_path):
    """`urvel view` with no display: exit 1 and one line naming the web viewer, instead of exit 0."""
    code, _, err = run80("run", str(EXERCISE), "-q", "--no-mcap", "--set", "simulation.duration=0.5",
                         "--set", "schedule=[]", "--out", "out", cwd=tmp_path)  # fmt: skip
    assert code == 0, err
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    proc = urvel("view", "out/run.rrd", cwd=tmp_path, env=env)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    assert "rerun --web-viewer out/run.rrd" in err


def test_bad_input_with_a_large_angle_is_still_one_line(tmp_path):
    """A scenario refused for another reason prints only its error, not the angle warning before it."""
    (tmp_path / "s.yaml").write_text(POSE.format(rpy="7.0, 0, 0") + "  j: {joints: [0, 0, 0, 0, 0]}\n")
    code, _, err = run80("check", "s.yaml", cwd=tmp_path)
    assert code == 2 and len(err.splitlines()) == 1 and err.startswith("error: s.yaml: targets.j")
