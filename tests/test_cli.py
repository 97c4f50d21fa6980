"""The command line: runs write their folder; bad input gets one line, exit 2, and writes nothing."""

import json
import textwrap
from pathlib import Path

import pytest
import yaml
from helpers import invoke

from urvel.cli import default_scenario
from urvel.scenario import load

GOOD = """
name: tiny
simulation: {dt: 0.002, duration: 0.2}
targets:
  t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}
singular:
  s1: [0, -pi/2, 0, -pi/2, 0, 0]
schedule:
  - {at: 0.0, target: t1}
"""


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_run_writes_summary_and_resolved_scenario(tmp_path):
    """`urvel run` writes summary.json with the documented keys (docs/outputs.md) and a scenario.yaml that loads back equal."""
    path = write(tmp_path, GOOD)
    result = invoke("run", str(path), "--no-mcap", "--no-rrd", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    out = tmp_path / "recordings" / "tiny"
    summary = json.loads((out / "summary.json").read_text())
    for key in (
        "final_position_error_m", "final_orientation_error_rad", "max_joint_speed_rad_s", "saturated_fraction",
        "min_manipulability", "min_position_manipulability", "min_orientation_manipulability", "min_sigma",
        "joint_limit_hits", "pinv_fallbacks", "steps", "dt_s", "wall_time_s", "segments",
    ):  # fmt: skip
        assert key in summary, key
    assert summary["steps"] == 100 and summary["complete"] is True
    assert summary["segments"][0]["target"] == "t1" and summary["segments"][0]["start_s"] == 0.0
    resolved, _ = load(out / "scenario.yaml")
    original, _ = load(path)
    assert resolved.model_dump(exclude={"urvel_version"}) == original.model_dump(exclude={"urvel_version"})
    assert yaml.safe_load((out / "scenario.yaml").read_text())["urvel_version"]
    assert not list(out.glob(".*partial"))
    assert "t1" in result.output


def test_set_override_is_validated_and_applied(tmp_path):
    """--set changes a key, and the run folder records the overridden value."""
    path = write(tmp_path, GOOD)
    result = invoke(
        "run",
        str(path),
        "--no-mcap",
        "--no-rrd",
        "--set",
        "controller.lambda=0.2",
        "--out",
        "o",
        cwd=tmp_path,
    )
    assert result.exit_code == 0, result.output
    assert yaml.safe_load((tmp_path / "o" / "scenario.yaml").read_text())["controller"]["lambda"] == 0.2


BAD = {
    "unknown key": ("controller: {lamda: 0.1}", "s.yaml: controller.lamda: unknown key"),
    "wrong shape": ("targets: {t1: {position: [1, 2], rotation: {rpy: [0, 0, 0]}}}",
                    "s.yaml: targets.t1.position: List should have at least 3 items after validation, not 2"),
    "joint count": ("targets: {t1: {joints: [0, 0, 0, 0, 0]}}", "s.yaml: targets.t1.joints: expected 6 joint angles, got 5"),
    "non-unit quaternion": ("targets: {t1: {position: [0.3, 0, 0.2], rotation: {quaternion: [1, 1, 0, 0]}}}",
                            "s.yaml: targets.t1.rotation: quaternion must be unit to 1e-6 (norm 1.41421356)"),
    "negative lambda": ("controller: {lambda: -0.1}", "s.yaml: controller.lambda: Input should be greater than or equal to 0"),
    "negative dt": ("simulation: {dt: -0.1}", "s.yaml: simulation.dt: Input should be greater than 0"),
    "at beyond duration": ("simulation: {duration: 1.0}\nschedule: [{at: 2.0, target: t1}]",
                           "s.yaml: schedule.0.at: 2.0 s is beyond the duration 1.0 s"),
    "missing target": ("schedule: [{at: 0.0, target: nope}]", "s.yaml: schedule.0.target: unknown target 'nope' (known: t1)"),
    "unknown robot": ("robot: {model: ur7}",
                      "s.yaml: robot.model: unknown robot 'ur7' (known: ur3, ur5, ur10, ur3e, ur5e, ur10e, ur16e, ur20, ur30)"),
    "bad angle": ("targets: {t1: {joints: [pi/x, 0, 0, 0, 0, 0]}}",
                  "s.yaml: targets.t1.joints.0: cannot parse angle 'pi/x' (use numbers, pi, + - * / and an optional 'deg' suffix)"),
    "no eval": ("targets: {t1: {joints: ['__import__(\"os\")', 0, 0, 0, 0, 0]}}",
                "s.yaml: targets.t1.joints.0: cannot parse angle '__import__(\"os\")' (use numbers, pi, + - * / and an optional 'deg' suffix)"),
    "name clash": ("singular: {tool0: [0, 0, 0, 0, 0, 0]}", "s.yaml: singular.tool0: name 'tool0' is already a frame of ur3e"),
    "yaml syntax": ("controller: {lambda: [0.1}", "s.yaml: line 3, column 26: YAML syntax error: expected ',' or ']', but got '}'"),
}  # fmt: skip


def _bad_scenario(extra: str) -> str:
    # `extra` may bring its own targets: a second targets: key would be refused as a duplicate
    targets = (
        "" if extra.startswith("targets:") else "targets: {t1: {joints: [0.3, -1.2, 1.5, -1.8, -1.5, 0.2]}}\n"
    )
    return f"name: bad\n{targets}{extra}\n"


@pytest.mark.parametrize("kind", list(BAD))
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, kind):
    """Each kind of bad input: exit 2, exactly `error: <file>: <key>: <what>` on stderr, no folder."""
    extra, message = BAD[kind]
    write(tmp_path, _bad_scenario(extra))
    result = invoke("run", "s.yaml", cwd=tmp_path)
    assert result.exit_code == 2
    assert result.stderr == f"error: {message}\n"
    assert "Traceback" not in result.output
    assert not (tmp_path / "recordings").exists()


def test_missing_file_and_bad_override(tmp_path):
    """A missing file and an override of an unknown key are bad input too."""
    result = invoke("run", "nope.yaml", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (2, "error: nope.yaml: file not found\n")
    write(tmp_path, GOOD)
    result = invoke("run", "s.yaml", "--set", "controller.lamda=1", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (2, "error: s.yaml: --set controller.lamda: unknown key\n")
    result = invoke("run", "s.yaml", "--set", "controller", cwd=tmp_path)
    assert (result.exit_code, result.stderr) == (
        2,
        "error: s.yaml: --set: expected path=value, got 'controller'\n",
    )
    assert not (tmp_path / "recordings").exists()


def test_unknown_frame_lists_known_frames(tmp_path):
    """A URDF robot with a tool frame it does not have: exit 2, naming the frames it has."""
    from urvel.robots import ur_description_dir

    urdf = ur_description_dir() / "urdf" / "ur5_robot.urdf"
    write(tmp_path, _bad_scenario(f"robot: {{urdf: {urdf}, tool_frame: flange}}"))
    result = invoke("run", "s.yaml", cwd=tmp_path)
    assert result.exit_code == 2
    assert result.stderr.startswith("error: s.yaml: robot.tool_frame: unknown frame 'flange' (known: world, ")
    assert "tool0" in result.stderr and result.stderr.count("\n") == 1


def test_unwritable_run_folder_is_exit_1(tmp_path):
    """A file in the way of the run folder: exit 1 with one line."""
    write(tmp_path, GOOD)
    (tmp_path / "blocker").write_text("")
    result = invoke("run", "s.yaml", "--out", "blocker/run", "--no-mcap", "--no-rrd", cwd=tmp_path)
    assert result.exit_code == 1
    assert result.stderr.startswith("error: blocker/run: ") and result.stderr.count("\n") == 1


def test_check_warns_about_singular_targets(tmp_path):
    """`urvel check` prints each goal and warns when a target configuration is singular."""
    write(tmp_path, _bad_scenario("singular: {s1: [0, -pi/2, 0, -pi/2, 0, 0]}").replace(
        "[0.3, -1.2, 1.5, -1.8, -1.5, 0.2]", "[0.3, -1.2, 0.0, -1.8, -1.5, 0.2]"))  # fmt: skip
    result = invoke("check", "s.yaml", cwd=tmp_path)
    assert result.exit_code == 0, result.output
    assert "s1" in result.output and "warning" in result.output and "t1" in result.output


def test_exercise_scenario_ships_in_package_and_configs():
    """The default scenario is packaged, and configs/exercise_5_4.yaml is the same file."""
    repo = Path(__file__).resolve().parents[1]
    assert default_scenario().read_bytes() == (repo / "configs" / "exercise_5_4.yaml").read_bytes()


def test_schema_and_robots_commands(tmp_path):
    """`urvel schema` prints a JSON Schema naming the sections; `urvel robots` lists every model."""
    schema = json.loads(invoke("schema", cwd=tmp_path).output)
    assert {"robot", "controller", "targets", "schedule"} <= set(schema["properties"])
    out = invoke("robots", cwd=tmp_path).output
    assert all(name in out for name in ("ur3", "ur5e", "ur30"))
