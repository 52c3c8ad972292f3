"""What arms cost: ``bayesarb compare`` with the paper's two arms against all five.

    .venv/bin/python benchmarks/bench_arms.py [--scenario scenarios/paper.yaml] [--trials 60] [--jobs 2]
        [--repeats 1]

Runs, in the same session and alternating, ``compare SCENARIO --trials N`` (baseline,
proposed) and ``compare SCENARIO --trials N --arms
baseline,proposed,baseline-tiebreak,reactive,oracle-bias`` as a user would (a fresh
process each, so start-up and plugin loading count), keeps each one's fastest wall time
over ``--repeats`` and prints both with their ratio. Adding arms should cost only their
trials: five arms run 2.5× the episodes of two (fewer ticks than that: the new arms'
episodes are short), and the target is at most 3× the time.
Also checks that the five-arm run reproduces the two-arm run's numbers for the two
shared arms (same seeds).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FIVE = "baseline,proposed,baseline-tiebreak,reactive,oracle-bias"


def _compare(scenario: str, trials: int, jobs: int, arms: str | None) -> tuple[float, dict]:
    exe = Path(sys.executable).with_name("bayesarb")
    cmd = [str(exe), "compare", scenario, "--trials", str(trials), "--jobs", str(jobs), "--no-progress", "--json"]
    if arms:
        cmd += ["--arms", arms]
    started = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return time.perf_counter() - started, json.loads(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default=str(REPO / "scenarios" / "paper.yaml"))
    ap.add_argument("--trials", type=int, default=60)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    best: dict[str, float] = {}
    docs: dict[str, dict] = {}
    for _ in range(args.repeats):
        for label, arms in (("2 arms", None), ("5 arms", FIVE)):
            wall, doc = _compare(args.scenario, args.trials, args.jobs, arms)
            best[label] = min(best.get(label, wall), wall)
            docs[label] = doc
    two, five = best["2 arms"], best["5 arms"]

    def ticks(doc: dict) -> int:
        return sum(sum(a["behavior_ticks"].values()) for a in doc["arms"].values())

    work = ticks(docs["5 arms"]) / ticks(docs["2 arms"])
    print(f"{Path(args.scenario).name}: {args.trials} trials per arm, {args.jobs} job(s), "
          f"fastest of {args.repeats}")
    print(f"  {'2 arms (baseline,proposed)':<50} {two:7.1f} s")
    print(f"  {'5 arms (+ baseline-tiebreak,reactive,oracle-bias)':<50} {five:7.1f} s   x{five / two:.2f} of two arms "
          f"(target <= x3.00; 2.5x the trials, x{work:.2f} the control ticks)")
    same = all(docs["2 arms"]["arms"][a] == docs["5 arms"]["arms"][a] for a in ("baseline", "proposed"))
    print(f"  the shared arms' numbers are {'identical' if same else 'DIFFERENT'} in both runs")
    for arm, a in docs["5 arms"]["arms"].items():
        print(f"    {arm:<18} {a['successes']:>3}/{a['trials']}  mean ticks/trial "
              f"{sum(a['behavior_ticks'].values()) / a['trials']:.0f}")


if __name__ == "__main__":
    main()
