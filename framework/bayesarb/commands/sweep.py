"""``bayesarb sweep``: a scenario's arms at every point of a parameter grid or of random samples.

``--out DIR`` receives ``sweep.json`` (the sweep, its points, its hash), ``trials.jsonl``
(one line per trial, appended and flushed as each ends) and, when every trial is
recorded, ``summary.json``; until then an ``INCOMPLETE`` marker says the folder is not a
finished result. ``--resume`` runs only the trials the folder lacks.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import InputError
from ..executors import Progress, TrialOutcome, make_executor
from ..sweep import SweepFolder, load_sweep

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    plan = load_sweep(args.sweep)
    if args.dry_run:
        if args.json:
            print(json.dumps({"sweep": plan.name, "hash": plan.hash, "parameters": plan.parameters,
                              "arms": plan.arms, "reference": plan.reference, "trials_per_point": plan.spec.trials,
                              "seed": plan.spec.seed, "trials_total": plan.total,
                              "points": [{"point": p.index, "values": p.values, "seed": p.seed}
                                         for p in plan.points]}, indent=2))
        else:
            print(plan.describe())
        return 0
    if args.out is None:
        raise InputError("--out DIR is required (where the trials and the summary go); --dry-run needs none",
                         key_path="out")
    executor = make_executor(args.executor, args.jobs, args.scheduler)
    folder = SweepFolder(plan, args.out, resume=args.resume)
    folder.check()  # before a cluster starts: a folder that cannot be used fails at once
    try:
        executor.start()  # before the folder is touched: an unreachable scheduler leaves nothing behind
        folder.open()
    except BaseException:
        executor.close()
        raise
    todo = folder.missing()
    out = Path(args.out)
    if folder.ignored_lines:
        print(f"bayesarb sweep: ignored {folder.ignored_lines} unusable line(s) of {out / 'trials.jsonl'} "
              "(a half-written last line, a damaged record or a repeat); their trials run again", file=sys.stderr)
    print(f"sweep {plan.name}: {len(plan.points)} point(s), {plan.total} trials; "
          f"{plan.total - len(todo)} already recorded, {len(todo)} to run on {executor.describe()}; "
          f"seed {plan.spec.seed}", file=sys.stderr)
    progress = Progress(plan.total, plan.total - len(todo), plan.name, enabled=not args.no_progress)
    input_problem: list[TrialOutcome] = []

    def on_result(outcome: TrialOutcome) -> None:
        if outcome.error is not None and outcome.error.get("input_error"):
            # the same for every trial (a plugin or file the worker lacks): stop, exit 2
            input_problem.append(outcome)
            raise InputError(f"{outcome.error['message']} (on worker {outcome.worker})")
        if folder.add(outcome):
            progress.update(outcome)

    try:
        with executor:
            try:
                executor.run(plan.job(), todo, on_result)
            finally:
                progress.close()
    except BaseException:
        folder.close()
        print(f"bayesarb sweep: {len(folder.records)} of {plan.total} trials are recorded in "
              f"{out / 'trials.jsonl'}; continue with: bayesarb sweep {args.sweep} --out {out} --resume",
              file=sys.stderr)
        raise
    cost = progress.cost(executor.workers)
    cost.update(executor=executor.name, startup_s=round(executor.startup_s, 3))
    summary = folder.finish(cost)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
        print(f"wrote {out / 'summary.json'} and {out / 'trials.jsonl'} (plot them with: bayesarb plot {out})")
    startup = f"; {executor.name} start-up {executor.startup_s:.1f} s (not counted)" if executor.startup_s else ""
    print(f"{cost['trials']} trials in {cost['wall_time_s']:.1f} s: {cost['trials_per_s']:.1f} trials/s on "
          f"{executor.workers} worker(s), parallel efficiency {cost['parallel_efficiency']:.2f}{startup}",
          file=sys.stderr)
    if summary["failed"]:
        print(f"bayesarb sweep: {summary['failed']} trial(s) failed; their errors and seeds are in "
              f"{out / 'trials.jsonl'} (outcome \"error\")", file=sys.stderr)
    return 0


def format_summary(summary: dict) -> str:
    """One line per point and arm: values, successes, rate and Wilson interval, Holm p."""
    params = summary["parameters"]
    lines = [f"sweep {summary['sweep']}: {len(summary['points'])} point(s), arms {', '.join(summary['arms'])}, "
             f"{summary['trials_per_point']} trials per point and arm, seed {summary['seed']}"
             + (f", {summary['failed']} failed" if summary["failed"] else "")]
    header = "  ".join(f"{p:>14}" for p in params)
    lines.append(f"{header}  {'arm':<12} {'success':>8} {'rate':>6}  {'95% CI':<15} {'p (Holm)':>9}")
    for point in summary["points"]:
        vals = "  ".join(f"{_short(point['values'][p]):>14}" for p in params)
        tests = {t["arm"]: t["p_holm"] for t in point["tests"]}
        for arm in summary["arms"]:
            a = point["arms"][arm]
            lo, hi = a["ci95"]
            p = tests.get(arm)
            ptext = "ref" if arm == summary["reference"] else ("-" if p is None else f"{p:.3g}")
            fail = f"  ({a['failed']} failed)" if a["failed"] else ""
            lines.append(f"{vals}  {arm:<12} {a['successes']:>4}/{a['trials']:<3} {100 * a['success_rate']:5.1f}%  "
                         f"[{100 * lo:5.1f}, {100 * hi:5.1f}]%  {ptext:>9}{fail}")
    return "\n".join(lines)


def _short(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else json.dumps(v)
