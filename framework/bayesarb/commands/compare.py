"""``bayesarb compare``: arms side by side on the same seeds (DESIGN §7–§8); by default
the paper's two, the behavior network alone (β ≡ 0) and the proposed architecture.
``--arms a,b,c`` picks any registered or scenario-defined arms, ``--reference`` the arm the
others are tested against (default ``baseline``).

``--out DIR`` writes::

    summary.json              what --json prints, plus the run's context (seeds, jobs, wall
                              time, scenario file, layouts of the traced trials)
    trials.jsonl              one line per trial: {"arm", "seed", "index", "summary"}
    traces/<arm>-<seed>.jsonl per-tick traces of the first few trials of each arm (same starts)

Every file is written atomically at the end. While the trials run, the folder holds an
``INCOMPLETE`` marker (:func:`bayesarb.fileio.mark_incomplete`; what an earlier comparison
left there is removed once the marker is in place, :func:`bayesarb.results.begin`) and
each finished trial is appended to ``trials.partial.jsonl`` the moment it ends, so an
interruption keeps every finished trial and never leaves a folder that looks finished
(``bayesarb plot`` refuses it). The partial file and the marker go once ``summary.json``
is in place.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import asdict
from pathlib import Path
from typing import Any, TextIO

from .. import results as results_folder
from ..arms import DEFAULT_ARMS, DEFAULT_REFERENCE, check_arms, check_scenario_arms, describe_arm, parse_arm_list
from ..errors import InputError
from ..kit import terms_of
from ..executors import make_executor
from ..experiment import TrialResult, compare_statistics, run_trials, trial_seeds
from ..fileio import atomic_write_json, atomic_write_jsonl, mark_complete
from ..scenario import Scenario, load_scenario, sample_layout

__all__ = ["run", "TRACE_TRIALS", "comparison_document", "scene_context"]

#: how many trials per arm keep their per-tick trace for ``bayesarb plot``
TRACE_TRIALS = 3


def comparison_document(scenario: Scenario, trials: int, seed: int, results: list[TrialResult],
                        arms: list[str] | tuple[str, ...] = DEFAULT_ARMS, reference: str | None = None) -> dict[str, Any]:
    """What ``compare --json`` prints: ``{"scenario", "trials", "seed", "arms", "fisher_p",
    "reference", "pairwise"}`` (``fisher_p``: baseline vs proposed, unadjusted, when both ran)."""
    stats = compare_statistics(results, arms, moving=scenario.moving_obstacle_names(), reference=reference)
    return {"scenario": scenario.name, "trials": int(trials), "seed": int(seed), "arms": stats["arms"],
            "fisher_p": stats["fisher_p"], "reference": stats["reference"], "pairwise": stats["pairwise"]}


def _layout_json(scenario: Scenario, seed: int) -> dict[str, Any]:
    layout = sample_layout(scenario, seed)
    return {
        "cylinders": [asdict(c) for c in layout.cylinders],
        "robot": list(layout.robot),
        "moving": [{k: v for k, v in asdict(m).items() if k != "params"} for m in layout.moving],
    }


def scene_context(scenario: Scenario, scenario_file: str, seeds: list[int]) -> dict[str, Any]:
    """What a results folder's summary.json keeps to draw its traced trials without the
    scenario file: the arena, the goal, the robot and each traced seed's layout."""
    return {
        "scenario_file": str(Path(scenario_file).resolve()),
        "arena": scenario.arena.model_dump(mode="json"),
        "goal": scenario.goal.model_dump(mode="json"),
        "robot": scenario.robot.model_dump(mode="json"),
        "control_step": scenario.control_step,
        "layouts": {str(s): _layout_json(scenario, s) for s in seeds},
        "robot_terms": terms_of(scenario).to_json(),
    }


def _open_partial(out: Path) -> TextIO:
    # an earlier comparison's summary, trials and traces must not outlive this run's start
    results_folder.begin(out, "compare", stale=("trials.jsonl", "traces", "fig2_success.png",
                                                "fig3_behaviors_angles.png", "fig4_trajectory.png",
                                                "fig5_same_direction.png"))
    try:
        return open(out / "trials.partial.jsonl", "w", encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot write results: {exc.strerror or exc}", file=out) from None


def run(args: argparse.Namespace) -> int:
    if args.out:
        results_folder.check(args.out, "compare")  # before the trials, not after them
    scenario = load_scenario(args.scenario, args.overrides).with_overrides(world=args.world, **{"controller.engine": args.engine})
    seed = scenario.seed if args.seed is None else int(args.seed)
    arms = parse_arm_list(args.arms) or list(DEFAULT_ARMS)
    reference = args.reference
    if reference is None:
        reference = DEFAULT_REFERENCE if DEFAULT_REFERENCE in arms else arms[0]
    check_arms(scenario, arms, reference=reference)
    check_scenario_arms(scenario)  # every declared arm, not only those run: before any trial
    if args.truth and not args.out:
        raise InputError("--truth records the ground truth in the traces: it needs --out DIR")
    if getattr(args, "traces", None) is not None and not args.out:
        raise InputError("--traces keeps per-tick traces in the results folder: it needs --out DIR")
    executor = make_executor(args.executor, args.jobs, args.scheduler)
    out = Path(args.out) if args.out else None
    traces_wanted = TRACE_TRIALS if getattr(args, "traces", None) is None else int(args.traces)
    n_traced = min(traces_wanted, args.trials) if out is not None else 0

    try:
        executor.start()  # a cluster or scheduler connection first: if it fails, the folder is untouched
        partial = _open_partial(out) if out is not None else None
    except BaseException:
        executor.close()
        raise
    traces: dict[tuple[str, int], list[dict[str, Any]]] = {}

    def on_result(r: TrialResult) -> None:
        if partial is not None:
            partial.write(json.dumps(r.to_json(), separators=(",", ":")) + "\n")
            partial.flush()
        if r.trace is not None:
            traces[(r.arm, r.seed)] = r.trace

    started = time.perf_counter()
    try:
        with executor:
            results = run_trials(scenario, arms, trials=args.trials, seed=seed, executor=executor,
                                 progress=not args.no_progress, trace_trials=n_traced, on_result=on_result,
                                 truth=args.truth)
    except BaseException:
        if partial is not None and out is not None:  # (a partial file is only written to --out)
            partial.close()
            print(f"bayesarb compare: the finished trials are kept in {out / 'trials.partial.jsonl'}; "
                  f"the folder is marked incomplete", file=sys.stderr)
        raise
    wall = time.perf_counter() - started - executor.startup_s
    jobs = executor.workers
    doc = comparison_document(scenario, args.trials, seed, results, arms, reference)

    if out is not None and partial is not None:
        partial.close()
        traced_seeds = trial_seeds(seed, n_traced)
        trace_files = []
        for arm in arms:
            for s in traced_seeds:
                name = f"traces/{arm}-{s}.jsonl"
                atomic_write_jsonl(out / name, traces[(arm, s)])
                trace_files.append(name)
        atomic_write_jsonl(out / "trials.jsonl", (r.to_json() for r in results))
        summary = dict(doc)
        summary.update({
            "world": scenario.world,
            "engine": scenario.controller.engine,
            "arm_descriptions": {a: describe_arm(scenario, a) for a in arms},
            "jobs": jobs,
            "executor": executor.name,
            "wall_time_s": round(wall, 3),
            "trial_seeds": trial_seeds(seed, args.trials),
            "trace_seeds": traced_seeds,
            "traces": trace_files,
        })
        summary.update(scene_context(scenario, args.scenario, traced_seeds))
        # the summary last: a summary.json on disk means the whole comparison finished
        atomic_write_json(out / "summary.json", summary)
        (out / "trials.partial.jsonl").unlink(missing_ok=True)
        mark_complete(out)

    if args.json:
        print(json.dumps(doc, indent=2))
    else:
        print(format_table(doc, scenario, jobs=jobs, wall_s=wall))
        if out is not None:
            print(f"wrote {out / 'summary.json'}, trials.jsonl and {len(arms) * n_traced} traces "
                  f"(plot them with: bayesarb plot {out})")
    return 0


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def format_table(doc: dict[str, Any], scenario: Scenario, jobs: int, wall_s: float) -> str:
    """The human-readable comparison: per arm the rates with Wilson intervals, time to goal,
    path and clearance; then Fisher's tests against the reference arm (Holm-adjusted)."""
    arms = list(doc["arms"])
    width = max(16, *(len(a) + (8 if a == "baseline" else 0) + 1 for a in arms))
    lines = [
        f"scenario {doc['scenario']}  (world {scenario.world}, engine {scenario.controller.engine})",
        f"{doc['trials']} trials per arm on the same seeds, seed {doc['seed']}, "
        f"{jobs} job(s), wall time {wall_s:.1f} s",
        "",
        f"{'arm':<{width}} {'success':>7} {'rate':>6}  {'95% CI':<16}  {'collision':>9} {'timeout':>8} "
        f"{'time to goal':>12} {'path':>7} {'clearance':>9}",
    ]
    for arm in arms:
        a = doc["arms"][arm]
        lo, hi = a["ci95"]
        ttg = "-" if a["mean_time_to_goal_s"] is None else f"{a['mean_time_to_goal_s']:.1f} s"
        path = "-" if a["mean_path_length_m"] is None else f"{a['mean_path_length_m']:.2f} m"
        clear = "-" if a.get("mean_min_clearance_m") is None else f"{1000 * a['mean_min_clearance_m']:.0f} mm"
        label = arm + (" (β ≡ 0)" if arm == "baseline" else "")
        count = f"{a['successes']}/{a['trials']}"
        ci = f"[{_pct(lo)}, {_pct(hi)}]"
        lines.append(
            f"{label:<{width}} {count:>7} {_pct(a['success_rate']):>6}  {ci:<16}  "
            f"{_pct(a['collision_rate']):>9} {_pct(a['timeout_rate']):>8} {ttg:>12} {path:>7} {clear:>9}")
    p = doc["fisher_p"]
    lines.append("")
    if p is not None:
        lines.append(f"Fisher's exact test on successes, baseline vs proposed (two-sided): p = {p:.3g}")
    pairs = doc.get("pairwise") or []
    if pairs and not (len(pairs) == 1 and p is not None and {pairs[0]["arm"], pairs[0]["reference"]}
                      == {"baseline", "proposed"}):
        lines.append(f"against {doc['reference']} (Fisher, two-sided; Holm-adjusted over {len(pairs)} tests):")
        for row in pairs:
            lines.append(f"  {row['arm']:<{width}} {100 * row['difference']:+6.1f} points  "
                         f"p = {row['fisher_p']:.3g}  adjusted p = {row['p_holm']:.3g}")
    parts = []
    for arm in arms:
        by = doc["arms"][arm]["collisions_by"]
        what = ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in by.items() if v or k != "other")
        parts.append(f"{arm}: {what}")
    lines.append("collisions by what was hit -- " + "; ".join(parts))
    return "\n".join(lines)
