"""`urvel live` end to end in a real browser: Playwright driving Debian's chromium (never `playwright
install`: CI installs chromium with apt-get, .ci/run). The page changes λ, the target and reset, stops
the session; the folder's scenario.yaml replays to the same summary.json and series.npz."""

from __future__ import annotations

import base64
import json
import re
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import urvel

CHROMIUM = "/usr/bin/chromium"
ROOT = Path(__file__).resolve().parents[1]


def readout(page, name: str) -> str:
    """The text of a readout (data-readout=name), read at once: the readouts are redrawn 20 times a second,
    so a locator's element is often gone before it can be read."""
    script = f"document.querySelector('[data-readout={name}]')?.textContent ?? ''"
    return page.evaluate(script)


def wait_readout(page, name: str, ok, what: str, timeout_s: float = 60.0) -> str:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        text = readout(page, name)
        if text and ok(text):
            return text
        page.wait_for_timeout(100)
    raise AssertionError(f"the page's {name} never showed {what} (last: {readout(page, name)!r})")


def wait_sim_time(page, after_s: float) -> float:
    """Wait until the page shows a sim time past ``after_s``; the time shown."""
    text = wait_readout(page, "t_s", lambda t: float(t.removesuffix(" s")) > after_s, f"> {after_s} s")
    return float(text.removesuffix(" s"))


def screenshot(page, path: Path) -> None:
    """A capture through the DevTools protocol: page.screenshot waits for a quiet frame, which a page that
    redraws at 25 Hz in software WebGL may not give within its timeout."""
    data = page.context.new_cdp_session(page).send("Page.captureScreenshot", {"format": "png"})["data"]
    path.write_bytes(base64.b64decode(data))


@pytest.fixture
def browser():
    from playwright.sync_api import sync_playwright

    assert Path(CHROMIUM).is_file(), f"{CHROMIUM} is missing: apt-get install -y chromium (see .ci/run)"
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        yield b
        b.close()


def test_page_changes_are_logged_and_the_session_replays(tmp_path, browser):
    """λ, the target and reset changed on the page land in scenario.yaml at steps, and its replay by
    `urvel run` gives the same summary.json (but wall_time_s) and series.npz."""
    out = tmp_path / "live"
    args = ["live", str(ROOT / "configs/exercise_5_4.yaml"), "--port", "0", "--speed", "5"]
    proc = urvel(*args, "--no-mcap", "--no-rrd", "--out", str(out), "-q", cwd=tmp_path)
    page = browser.new_page(viewport={"width": 1000, "height": 700})
    page.set_default_timeout(90_000)  # software WebGL on a busy 2-core machine: a page can lag seconds
    try:
        line = proc.stdout.readline()
        assert re.fullmatch(r"dashboard: http://127\.0\.0\.1:\d+\n", line), (line, proc.stderr.read())
        page.goto(line.split(" ", 1)[1].strip())
        page.get_by_label("K_orientation", exact=True).wait_for(
            timeout=90_000
        )  # software WebGL on a busy machine: slow
        t = wait_sim_time(page, 0.2)

        lam = page.locator(
            "xpath=//label[normalize-space(.)='lambda']/following::input[@inputmode='decimal'][1]"
        )
        lam.fill("0.2")  # the number box sends as it changes
        wait_readout(page, "lam", lambda text: text == "0.2", "λ = 0.2")  # the loop's λ
        t = wait_sim_time(page, t + 1.0)

        page.get_by_role("combobox", name="target", exact=True).click()
        page.get_by_role("option", name="singular_2", exact=True).click()
        wait_readout(page, "status", lambda text: "target singular_2" in text, "the new target")
        t = wait_sim_time(page, t + 1.0)

        page.get_by_label("reset", exact=True).check()
        t = wait_sim_time(page, t + 1.0)
        page.get_by_role("button", name="stop").click()
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
    except BaseException:
        shot = tmp_path / "live-page-failure.png"
        try:
            screenshot(page, shot)
            print(f"screenshot of the page: {shot}")
        finally:
            proc.kill()
        raise

    schedule = yaml.safe_load((out / "scenario.yaml").read_text())["schedule"]
    dt = 0.002
    changes = {k: (ev["at"], v) for ev in schedule for k, v in ev.items() if k != "at"}
    assert changes["lambda"][1] == pytest.approx(0.2)
    assert changes["target"][1] == "singular_2"
    assert changes["reset"][1] is True
    assert changes["lambda"][0] < changes["target"][0] < changes["reset"][0]
    for at, _ in changes.values():
        assert abs(at / dt - round(at / dt)) < 1e-6, at  # at a step

    replay = tmp_path / "replay"
    run = urvel(
        "run", str(out / "scenario.yaml"), "--no-mcap", "--no-rrd", "--out", str(replay), cwd=tmp_path
    )
    _, err = run.communicate(timeout=120)
    assert run.returncode == 0, err
    live_summary, replay_summary = (json.loads((d / "summary.json").read_text()) for d in (out, replay))
    for s in (live_summary, replay_summary):
        s.pop("wall_time_s")
    assert live_summary == replay_summary
    with np.load(out / "series.npz") as a, np.load(replay / "series.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            np.testing.assert_array_equal(a[name], b[name], err_msg=name)
