"""How often the inferred motion class of the nearest obstacle is right, against the
world's ground truth (``bayesarb_khepera.truth``), for the paper's perception and for
``khepera-motion``.

Episodes are driven by the ``motion`` arm (``--driver ARM`` for another arm whose
perception reads odometry) with ``--truth`` rows; on every logged tick
where the nearest body (moving robot or static cylinder/wall) is near enough for a
sensor facing it to read above the presence threshold (about 36 mm), the
same readings are given to three readers, each judging static against moving:

* ``paper``: the ``khepera`` perception with the scenario's parameters and the paper's
  network ``bayesarb:paper_bayes`` (exact engine): *moving* when any direction node
  (``left_object`` ... ``rear_object``) has a change of sector ("front2left", ...) as its
  most probable state — how the paper's model reads motion;
* ``motion-raw``: the ``khepera-motion`` perception's ``motion_seen`` likelihood, its
  largest state;
* ``motion-filtered``: the motion model's ``obstacle`` node, filtered by the temporal
  network ``bayesarb:motion_bayes`` over the episode.

A reading of ``none`` on such a tick counts as wrong. Printed per scenario and in all:
accuracy on the static ticks, on the moving ticks and their mean (balanced accuracy),
with the paper's as the baseline of the ratio.

Run: ``.venv/bin/python benchmarks/motion_perception.py [--episodes N] [--seed S] [--json]``.
Seeds: episode k of a scenario uses the scenario's seed + k (``--seed`` offsets them).
"""

from __future__ import annotations

import argparse
import math
import json
import sys
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ("crossing", "head_on", "head_on_slow", "same_direction_left", "same_direction_right", "paper",
             "static_only")
CHANGE = {"left_object": (0, 2), "right_object": (0, 2), "front_object": (0, 2), "rear_object": (0, 2)}


def nearest_in_range(row: dict[str, Any], sensing_range: float) -> dict[str, Any] | None:
    """The trace row's nearest true body (moving or static) when it is in sensing range."""
    t = row.get("truth") or {}
    bodies = [b for b in (t.get("moving"), t.get("static")) if b is not None]
    if not bodies:
        return None
    near = min(bodies, key=lambda b: b["distance"])
    return near if near["distance"] < sensing_range else None


def truth_class(row: dict[str, Any], sensing_range: float) -> str | None:
    near = nearest_in_range(row, sensing_range)
    if near is None:
        return None
    return "moving" if near["kind"] == "moving" else "static"


def evaluate(name: str, episodes: int, seed_offset: int, extra: dict[str, Any] | None = None,
             driver: str = "motion-noevade") -> dict[str, Counter]:
    from bayesarb.arms import build_arm
    from bayesarb.bayesnet import Evidence, load_bayesnet
    from bayesarb.plugins import get_host
    from bayesarb.scenario import load_scenario
    from bayesarb_exact.engine import ExactEngine
    from bayesarb_khepera.motion_perception import (MOTION_NODE, MOTION_STATES, RECEDING_NODE, MotionPerception,
                                                    motion_class)
    from bayesarb_khepera.perception import KheperaPerception
    from bayesarb_khepera.sensors import IR_TABLE_MM, IR_TABLE_VALUES

    scenario = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    host = get_host()
    ctrl = build_arm(scenario, driver, host)
    params = dict(scenario.controller.perception_params or {})
    paper_net = load_bayesnet("bayesarb:paper_bayes")
    motion_net = load_bayesnet("bayesarb:motion_bayes")
    paper_engine, motion_engine = ExactEngine(paper_net), ExactEngine(motion_net)
    paper_keep = set(paper_net.node_names)
    scores = {k: Counter() for k in ("paper", "motion-raw", "motion-filtered", *AWAY_READERS)}
    # the distance (m) at which the noiseless IR reading falls to the presence threshold:
    # nearer, a sensor facing the body sees it
    threshold = float(params.get("presence_threshold", 100.0))
    seeing = float(np.interp(threshold, IR_TABLE_VALUES[::-1], IR_TABLE_MM[::-1])) / 1000.0
    for k in range(episodes):
        result = ctrl.run(int(scenario.seed) + seed_offset + k, trace=True, truth=True)
        paper_p = KheperaPerception(**params)
        motion_p = MotionPerception(**{**params, "behaviors": ["back_away"], **(extra or {})})
        motion_engine.reset()
        prev = None
        speed = 0.0  # the robot's forward speed over the tick before each row (its command)
        for row in result.trace:
            readings = {n: np.asarray(v, dtype=float) for n, v in row["readings"].items()}
            pp = paper_p.perceive(readings, prev if prev in paper_p.reported_behaviors else None)
            mp = motion_p.perceive(readings, prev)
            prev = row["running"]
            post_m = motion_engine.posteriors(Evidence(soft={MOTION_NODE: mp.evidence.soft[MOTION_NODE]}))
            want = truth_class(row, seeing)
            if want is None:
                continue
            ev = pp.evidence
            post_p = paper_engine.posteriors(Evidence(hard={k2: v for k2, v in ev.hard.items() if k2 in paper_keep},
                                                      soft={k2: v for k2, v in ev.soft.items() if k2 in paper_keep}))
            moving = any(int(np.argmax(post_p[n])) in idx for n, idx in CHANGE.items())
            present = any(int(np.argmax(post_p[n])) != 3 for n in CHANGE)
            got = {"paper": ("moving" if moving else "static") if present else "none",
                   "motion-raw": motion_class(MOTION_STATES[int(np.argmax(mp.evidence.soft[MOTION_NODE]))]),
                   "motion-filtered": motion_class(MOTION_STATES[int(np.argmax(post_m["obstacle"]))])}
            for reader, cls in got.items():
                scores[reader][(want, cls == want)] += 1
            away = away_class(row, seeing, speed)
            speed = 0.5 * (row["command"][0] + row["command"][1])
            if away is not None:
                recede = mp.evidence.soft[RECEDING_NODE]
                said = {"paper-go_away": int(np.argmax(post_p["distance_of_obstacles"])) == 1,
                        "motion-receding": recede[1] > recede[0]}
                for reader, yes in said.items():
                    scores[reader][(away, (away == "away") == yes)] += 1
    return scores


#: readers of "the obstacle moves away on its own": the paper's ``distance_of_obstacles``
#: (its most probable state ``go_away``) and khepera-motion's ``receding`` evidence
AWAY_READERS = ("paper-go_away", "motion-receding")
#: m/s of the nearest body's own motion along the line of sight that counts as moving away
AWAY_SPEED = 0.015


def away_class(row: dict[str, Any], sensing_range: float, speed: float) -> str | None:
    """``away`` when the nearest body in sensing range moves away from the robot on its
    own (its true range rate less the robot's own travel along the line of sight), else
    ``not_away``; ``None`` when nothing is in range."""
    near = nearest_in_range(row, sensing_range)
    if near is None:
        return None
    own = near["range_rate"] + speed * math.cos(math.radians(near["bearing_deg"]))
    return "away" if own > AWAY_SPEED else "not_away"


def summarise(scores: dict[str, Counter], classes: tuple[str, str] = ("static", "moving"),
              readers: tuple[str, ...] = ("paper", "motion-raw", "motion-filtered")) -> dict[str, dict[str, float | int]]:
    out = {}
    for reader in readers:
        c = scores[reader]
        row: dict[str, float | int] = {}
        accs = []
        for cls in classes:
            n = c[(cls, True)] + c[(cls, False)]
            row[f"{cls}_ticks"] = n
            row[f"{cls}_accuracy"] = c[(cls, True)] / n if n else float("nan")
            if n:
                accs.append(c[(cls, True)] / n)
        row["balanced_accuracy"] = float(np.mean(accs)) if accs else float("nan")
        out[reader] = row
    return out


def print_table(per_scenario: dict[str, Any], overall: dict[str, Any], classes: tuple[str, str],
                labels: tuple[str, str], base_reader: str) -> None:
    """One table: per scenario and in all, each reader's ticks and accuracy per class and
    its balanced accuracy, with ``base_reader``'s as the baseline of the ratio."""
    print(f"{'scenario':<22}{'reader':<17}{labels[0] + ' ticks':>13}{labels[0] + ' acc':>11}"
          f"{labels[1] + ' ticks':>13}{labels[1] + ' acc':>11}{'balanced':>10}{'vs paper':>9}")
    for name, rows in [*per_scenario.items(), ("ALL", overall)]:
        base = rows[base_reader]["balanced_accuracy"]
        for reader, r in rows.items():
            ratio = r["balanced_accuracy"] / base if base == base and base > 0 else float("nan")
            print(f"{name:<22}{reader:<17}{r[classes[0] + '_ticks']:>13}{r[classes[0] + '_accuracy']:>11.3f}"
                  f"{r[classes[1] + '_ticks']:>13}{r[classes[1] + '_accuracy']:>11.3f}"
                  f"{r['balanced_accuracy']:>10.3f}{ratio:>8.2f}x")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--seed", type=int, default=0, help="offset added to each scenario's seed")
    p.add_argument("--scenarios", default=",".join(SCENARIOS))
    p.add_argument("--param", action="append", default=[], metavar="KEY=YAML",
                   help="a khepera-motion parameter for the offline readers (repeatable)")
    p.add_argument("--driver", default="motion-noevade",
                   help="the arm that drives the episodes (default motion-noevade, the motion model "
                        "without evade; it must read odometry)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args()
    import yaml

    extra = {k: yaml.safe_load(v) for k, v in (item.split("=", 1) for item in args.param)}
    total = {k: Counter() for k in ("paper", "motion-raw", "motion-filtered", *AWAY_READERS)}
    report: dict[str, Any] = {"episodes": args.episodes, "seed_offset": args.seed, "scenarios": {}, "away": {}}
    for name in args.scenarios.split(","):
        scores = evaluate(name, args.episodes, args.seed, extra, args.driver)
        for k, c in scores.items():
            total[k].update(c)
        report["scenarios"][name] = summarise(scores)
        report["away"][name] = summarise(scores, ("away", "not_away"), AWAY_READERS)
    report["all"] = summarise(total)
    report["away_all"] = summarise(total, ("away", "not_away"), AWAY_READERS)
    if args.json:
        print(json.dumps(report, indent=2))
        return 0
    print(f"motion class of the nearest obstacle in IR range vs ground truth; {args.episodes} episodes per "
          f"scenario driven by the {args.driver} arm, seeds = scenario seed + {args.seed} + k")
    print_table(report["scenarios"], report["all"], ("static", "moving"), ("static", "moving"), "paper")
    print(f"\ndoes the nearest obstacle in range move away on its own (> {AWAY_SPEED} m/s along the line of sight)?")
    print_table(report["away"], report["away_all"], ("away", "not_away"), ("away", "other"), "paper-go_away")
    return 0


if __name__ == "__main__":
    sys.exit(main())
