"""Size and speed of ``bayesarb replay`` on a 60 s episode (600 ticks) with two arms.

    .venv/bin/python benchmarks/bench_replay.py [--keep DIR]

Builds a variant of scenarios/paper.yaml in which the robot is slow enough that both arms
run the whole 60 s (600 ticks) without reaching the goal, runs ``bayesarb compare
--trials 1 --out`` on it, then measures

* writing the page: ``bayesarb replay RESULTS --out page.html`` as a user runs it (the
  whole process, Python start-up included), and the same in-process (reading the traces,
  building the document, writing the file);
* the page's size;
* opening it in headless Chromium until it is interactive (the page sets
  ``data-ready`` on ``<body>`` once the first tick is drawn and the controls listen),
  against opening an empty page in the same browser (the baseline: the browser's own cost).

The targets: under 2 MB, interactive in under 1 s, written in under 2 s. Without Chromium
and selenium (``pip install -e '.[browser]'``) the browser figure is skipped.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "tests"))


def slow_paper(folder: Path) -> Path:
    """The paper scenario with a robot too slow to reach the goal in 60 s."""
    doc = yaml.safe_load((REPO / "scenarios/paper.yaml").read_text())
    doc["name"] = "paper-slow-robot"
    doc["robot"]["max_speed"] = 0.004
    for spec in doc["moving_obstacles"]:  # slow wanderers, so that they seldom hit the slow robot
        spec["speed"] = 0.01
    for key in ("behavior_network", "bayesian_network"):
        doc["controller"][key] = str((REPO / "scenarios" / doc["controller"][key]).resolve())
    path = folder / "paper_slow.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--keep", default=None, metavar="DIR", help="keep the results and the page here")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench-replay-"))
    work.mkdir(parents=True, exist_ok=True)
    exe = str(Path(sys.executable).with_name("bayesarb"))
    scenario = slow_paper(work)
    results = work / "results"
    subprocess.run([exe, "compare", str(scenario), "--trials", "3", "--no-progress", "--out",
                    str(results)], check=True, capture_output=True, text=True)
    from bayesarb.fileio import atomic_write_text
    from bayesarb.replay import discover, load_replay
    from bayesarb.replay_page import render_page

    # the traced trial whose shorter arm runs longest (the whole 60 s where one does)
    held = discover(results)
    seed = max(held.seeds(), key=lambda s: min(sum(1 for _ in held.traces[(a, s)].open()) for a in held.arms()))
    doc = load_replay(results, seed=seed)
    ticks = {ep["arm"]: ep["ticks"] for ep in doc["episodes"]}
    print(f"bayesarb replay on {scenario.name}: seed {doc['seed']}, ticks per arm {ticks}, "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    page = work / "page.html"
    cli = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        subprocess.run([exe, "replay", str(results), "--seed", str(seed), "--out", str(page)], check=True,
                       capture_output=True)
        cli.append(time.perf_counter() - start)
    inproc = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        atomic_write_text(work / "page2.html", render_page(load_replay(results, seed=seed)))
        inproc.append(time.perf_counter() - start)
    size = page.stat().st_size
    traces = sum(f.stat().st_size for f in (results / "traces").glob("*.jsonl"))
    print(f"  page size: {size / 1e6:.2f} MB (target < 2 MB; the two traces it reads: {traces / 1e6:.2f} MB, "
          f"ratio {size / traces:.2f})")
    print(f"  writing it, 'bayesarb replay ... --out' as a command: median {statistics.median(cli):.2f} s "
          f"(target < 2 s); in-process: median {statistics.median(inproc):.3f} s")
    try:
        from browser import BrowserUnavailable, chromium_driver
    except ImportError:
        print("  browser: skipped (tests/browser.py not importable)")
        return 0
    try:
        driver = chromium_driver()
    except BrowserUnavailable as exc:
        print(f"  browser: skipped ({exc})")
        return 0
    try:
        empty = work / "empty.html"
        empty.write_text("<!DOCTYPE html><html><body>empty</body></html>")
        base, opened = [], []
        for _ in range(args.repeats):
            start = time.perf_counter()
            driver.get(empty.as_uri())
            base.append(time.perf_counter() - start)
            start = time.perf_counter()
            driver.get(page.as_uri())
            while driver.execute_script("return document.body && document.body.dataset.ready") != "1":
                time.sleep(0.005)
            opened.append(time.perf_counter() - start)
        nav = driver.execute_script("const n = performance.getEntriesByType('navigation')[0]; "
                                    "return [n.domContentLoadedEventEnd, n.loadEventEnd];")
        errors = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    finally:
        driver.quit()
    b, o = statistics.median(base), statistics.median(opened)
    print(f"  headless Chromium, open until interactive: median {o:.3f} s (target < 1 s); an empty page: "
          f"{b:.3f} s; ratio {o / b:.1f}x; the browser's own timing of the last load: DOMContentLoaded "
          f"{nav[0] / 1000:.3f} s, load {nav[1] / 1000:.3f} s; console errors: {len(errors)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
