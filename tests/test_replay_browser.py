"""The replay page in a real browser (headless Chromium): it renders without console
errors, the slider and the keyboard move the drawn robot to the trace's position for that
tick and the activation panel to the trace's values, a hostile scenario name is text, and
a trace without behavior-network records still renders, with notes. Without a browser
these tests skip with the reason; under CI they fail instead (see tests/browser.py)."""

from __future__ import annotations

import base64
import json
from pathlib import Path

import pytest
from browser import require_browser
from replay_fixtures import HOSTILE, compare_results, read_rows

from bayesarb.cli import main

ROBOT_RGB = (0x1F, 0x4E, 0x99)  # the robot body's fill in the page


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return compare_results(tmp_path_factory.mktemp("replay-browser"))


@pytest.fixture(scope="module")
def driver():  # type: ignore[no-untyped-def]
    d = require_browser()
    yield d
    d.quit()


def _open(driver, page: Path) -> None:  # type: ignore[no-untyped-def]
    driver.get(page.as_uri())
    assert driver.execute_script("return document.body.dataset.ready") == "1"


def _errors(driver) -> list:  # type: ignore[no-untyped-def]
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def _robot_centres(driver) -> list[tuple[float, float]]:  # type: ignore[no-untyped-def]
    """The centroid of the robot-coloured pixels on each arena canvas, read from the canvas."""
    return [tuple(c) for c in driver.execute_script("""
        const [R, G, B] = arguments[0];
        return Array.from(document.querySelectorAll('canvas.arena')).map(function (cv) {
          const px = cv.getContext('2d').getImageData(0, 0, cv.width, cv.height).data;
          let sx = 0, sy = 0, n = 0;
          for (let i = 0; i < px.length; i += 4)
            if (px[i] === R && px[i + 1] === G && px[i + 2] === B) { const k = i / 4; sx += k % cv.width; sy += Math.floor(k / cv.width); n++; }
          return n ? [sx / n, sy / n] : [NaN, NaN];
        });""", list(ROBOT_RGB))]


def _expected_px(driver, rows_by_arm: list[list[dict]], tick: int) -> list[tuple[float, float]]:  # type: ignore[no-untyped-def]
    tf = driver.execute_script("return Array.from(document.querySelectorAll('canvas.arena')).map("
                               "c => [+c.dataset.scale, +c.dataset.ox, +c.dataset.oy]);")
    out = []
    for (scale, ox, oy), rows in zip(tf, rows_by_arm):
        x, y = rows[min(tick, len(rows) - 1)]["pose"][:2]
        out.append((ox + x * scale, oy - y * scale))
    return out


def test_slider_and_keys_move_the_robot_and_the_panel_to_the_trace(results: Path, driver, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    summary = json.loads((results / "summary.json").read_text())
    seed = summary["trace_seeds"][0]
    page = tmp_path / "replay.html"
    assert main(["replay", str(results), "--seed", str(seed), "--out", str(page)]) == 0
    rows = {arm: read_rows(results / "traces" / f"{arm}-{seed}.jsonl") for arm in summary["arms"]}
    _open(driver, page)
    assert _errors(driver) == []
    arms = driver.execute_script("return Array.from(document.querySelectorAll('section.arm')).map(s => s.dataset.arm);")
    assert arms == list(summary["arms"])
    by_arm = [rows[a] for a in arms]
    at0 = _robot_centres(driver)
    for (cx, cy), (ex, ey) in zip(at0, _expected_px(driver, by_arm, 0)):
        assert abs(cx - ex) <= 2.5 and abs(cy - ey) <= 2.5
    # drag the slider to a later tick, as the input event a user's drag fires
    tick = min(len(r) for r in by_arm) - 5
    driver.execute_script("const s = document.getElementById('slider'); s.value = arguments[0];"
                          "s.dispatchEvent(new Event('input', {bubbles: true}));", tick)
    later = _robot_centres(driver)
    for (cx, cy), (ex, ey), (x0, y0) in zip(later, _expected_px(driver, by_arm, tick), at0):
        assert abs(cx - ex) <= 2.5 and abs(cy - ey) <= 2.5
        assert abs(cx - x0) + abs(cy - y0) > 5, "the robot did not move on the canvas"
    assert driver.execute_script("return window.bayesarbReplay.tick()") == tick

    def panel(arm: str) -> dict[str, str]:
        return driver.execute_script(
            "const out = {}; document.querySelectorAll('section.arm[data-arm=\"' + arguments[0] + '\"] .act-value')"
            ".forEach(e => { out[e.dataset.module] = [e.dataset.value, e.textContent]; }); return out;", arm)

    def check(t: int) -> None:
        for arm in arms:
            t_arm = min(t, len(rows[arm]) - 1)  # an arm that ended shows its last tick
            record = rows[arm][t_arm]["record"]
            shown = panel(arm)
            assert set(shown) == set(record["activation"])
            for m, a in record["activation"].items():
                assert float(shown[m][0]) == round(a, 4) and shown[m][1] == f"{round(a, 4):.3f}"
            sel = driver.execute_script(
                "return document.querySelector('section.arm[data-arm=\"' + arguments[0] + '\"] .selected')"
                ".dataset.selected;", arm)
            assert sel == (rows[arm][t_arm]["selected"] or "none")

    check(tick)
    # the keyboard: one tick back, then Home
    from selenium.webdriver.common.keys import Keys

    body = driver.find_element("tag name", "body")
    body.send_keys(Keys.ARROW_LEFT)
    assert driver.execute_script("return window.bayesarbReplay.tick()") == tick - 1
    check(tick - 1)
    body.send_keys(Keys.HOME)
    assert driver.execute_script("return window.bayesarbReplay.tick()") == 0
    check(0)
    assert _robot_centres(driver) == at0
    # play at 8x: ticks go by on their own until pause
    import time

    driver.execute_script("const s = document.getElementById('speed'); s.value = '8';"
                          "s.dispatchEvent(new Event('change'));")
    driver.find_element("id", "play").click()
    time.sleep(0.6)
    driver.find_element("id", "play").click()
    played = driver.execute_script("return window.bayesarbReplay.tick()")
    assert played > 3
    time.sleep(0.3)
    assert driver.execute_script("return window.bayesarbReplay.tick()") == played, "pause did not stop it"
    check(played)
    shot = tmp_path / "replay.png"
    driver.save_screenshot(str(shot))
    assert shot.read_bytes().startswith(b"\x89PNG") and shot.stat().st_size > 20_000
    assert _errors(driver) == []


def test_hostile_name_renders_as_text_and_runs_nothing(results: Path, driver, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    page = tmp_path / "replay.html"
    assert main(["replay", str(results), "--out", str(page)]) == 0
    _open(driver, page)
    from selenium.common.exceptions import NoAlertPresentException

    with pytest.raises(NoAlertPresentException):
        driver.switch_to.alert.text  # noqa: B018 - reading it is what raises when there is no alert
    h1 = driver.execute_script("return document.getElementById('title').textContent")
    assert h1.startswith(HOSTILE + ", seed ")
    assert driver.title.startswith(HOSTILE)
    assert driver.execute_script("return document.querySelectorAll('script').length") == 2
    assert _errors(driver) == []


def test_a_trace_without_network_records_renders_with_notes(driver, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    trace = tmp_path / "old" / "baseline-3.jsonl"
    trace.parent.mkdir()
    trace.write_text("".join(json.dumps({"time": 0.1 * k, "pose": [0.1 + 0.01 * k, 0.2, 0.0]}) + "\n"
                             for k in range(30)))
    page = tmp_path / "old.html"
    assert main(["replay", str(trace), "--out", str(page)]) == 0
    _open(driver, page)
    notes = driver.execute_script("return Array.from(document.querySelectorAll('.note')).map(n => n.textContent);")
    text = " ".join(notes)
    assert "no behavior-network records" in text and "arena" in text and "no sensor readings" in text
    driver.execute_script("window.bayesarbReplay.seek(20)")
    (cx, cy), = _robot_centres(driver)
    (ex, ey), = _expected_px(driver, [read_rows(trace)], 20)
    assert abs(cx - ex) <= 2.5 and abs(cy - ey) <= 2.5
    png = base64.b64decode(driver.get_screenshot_as_base64())
    assert png.startswith(b"\x89PNG")
    assert _errors(driver) == []


def test_a_ragged_trace_renders_every_tick_without_errors(results: Path, driver, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    # rows of a real trace with fields missing here and there, as a third-party world or
    # perception might write them: every tick still draws, with no script error
    summary = json.loads((results / "summary.json").read_text())
    seed = summary["trace_seeds"][0]
    rows = read_rows(results / "traces" / f"proposed-{seed}.jsonl")
    drops = [("record",), ("readings", "obstacles"), ("effects", "bias", "posteriors"), ("propositions", "events"),
             ("selected", "running"), ()]
    ragged = [{k: v for k, v in r.items() if k not in drops[i % len(drops)]} for i, r in enumerate(rows)]
    folder = tmp_path / "ragged"
    (folder / "traces").mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps(summary))
    (folder / "traces" / f"proposed-{seed}.jsonl").write_text("".join(json.dumps(r) + "\n" for r in ragged))
    page = tmp_path / "ragged.html"
    assert main(["replay", str(folder), "--out", str(page)]) == 0
    _open(driver, page)
    for tick in range(len(rows)):
        driver.execute_script("window.bayesarbReplay.seek(arguments[0])", tick)
    assert driver.execute_script("return window.bayesarbReplay.tick()") == len(rows) - 1
    assert _errors(driver) == []
