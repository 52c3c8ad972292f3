"""``bayesarb run``: one episode of a scenario."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .. import results as results_folder
from ..control import run_episode
from ..errors import InputError
from ..fileio import atomic_write_json, atomic_write_jsonl, mark_complete
from ..scenario import load_scenario
from .compare import scene_context


def run(args: argparse.Namespace) -> int:
    if args.out:
        results_folder.check(args.out, "run")  # before the episode, not after it
    scenario = load_scenario(args.scenario, args.overrides).with_overrides(world=args.world, **{"controller.engine": args.engine})
    seed = scenario.seed if args.seed is None else args.seed
    if args.truth and not args.out:
        raise InputError("--truth records the ground truth in the trace: it needs --out DIR")
    from ..expect import check_expect, single_run_failures  # light module

    check_expect(scenario)  # before the episode: a misspelt expect.arm would skip the checks
    result = run_episode(scenario, seed=seed, arm=args.arm, trace=args.out is not None, truth=args.truth)
    summary = result.summary
    if args.out:
        # marked incomplete, the old summary gone; the trace first, the summary last
        out = results_folder.begin(args.out, "run", stale=("trace.jsonl",))
        atomic_write_jsonl(out / "trace.jsonl", result.trace)
        atomic_write_json(out / "summary.json", {**summary, **scene_context(scenario, args.scenario, [seed])})
        mark_complete(out)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        extra = f" (hit {summary['collided_with']})" if summary["collided_with"] else ""
        print(f"{summary['scenario']}: seed {seed}, {args.arm} arm, world {scenario.world}: "
              f"{summary['outcome']}{extra} after {summary['time_s']:.1f} s ({summary['ticks']} ticks), "
              f"path {summary['path_length_m']:.2f} m")
        print("behaviors: " + ", ".join(f"{k} {v}" for k, v in summary["behaviors"].items()))
        if args.out:
            print(f"wrote {Path(args.out) / 'summary.json'} and trace.jsonl")
    failures = single_run_failures(scenario, summary)
    for f in failures:
        print(f"expectation failed: {f}")
    return 1 if failures else 0
