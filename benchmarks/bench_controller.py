"""Controller ticks per second on the paper scenario (kinematic world, one core), with a
per-piece breakdown, against the reference implementation, and the wall time of
``bayesarb compare`` with one and two workers.

    .venv/bin/python benchmarks/bench_controller.py [--scenario scenarios/paper.yaml] [--trials 20]
        [--rounds 3] [--reference COMMIT] [--no-reference] [--no-frozen] [--compare-trials 60] [--no-compare]
        [--clock wall|cpu]

A tick is the whole of DESIGN §3: IR and light reads (16 IR rays, 8 light values),
perception, exact inference and β (proposed arm), the behavior network step, the
running behavior's command and the world step (moving obstacles casting their rays).
Both arms run the first ``--trials`` seeds of ``trial_seeds(scenario.seed, n)``,
untraced, in this process (one core; BLAS on one thread unless ``OPENBLAS_NUM_THREADS``
says otherwise).

The breakdown runs the same episodes again with a timer around each piece; the timers
cost a little, so the pieces add up to slightly more than a plain tick. "loop" is what
is left: the control loop itself and the behaviors' commands.

Two baselines run in the same invocation, each the current tree with the loop's files
(:data:`OPTIMISED`: the kinematic world, the Khepera kit, the ``maes`` dynamics, the
control loop, ``compute_bias``) replaced, so the exact engine is the same in all three
(its own speed-up is measured by ``benchmarks/bench_exact.py``):

* "frozen": those files as they were before the loop lost its Python-float twins
  (commit 02cd873), kept in this repository as :data:`FROZEN` (a ``git archive`` of
  them), so the figure never depends on the history being there;
* "ref": those files at ``--reference`` (default: the commit before the loop's
  performance work), read from the git history.

Each runs in a subprocess with its files first on ``sys.path``, on the same scenario and
seeds. The trees take turns, ``--rounds`` times (the current tree, then each baseline),
and within a tree the two arms take turns seed by seed; per tree, arm and seed the
fastest round counts, so that a change in the machine's load during the run does not
favour whichever tree or arm ran first. Run on an otherwise idle
machine: other processes on the cores show up in the figures (the ratios, measured in
the same run, suffer less). ``--clock cpu`` times the ticks by this thread's CPU time
instead of the wall clock, so that the time the process waits for a core shared with
others does not count (what they do to the caches still does); ``bayesarb compare``'s
wall time is always the wall clock's.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parent.parent

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core (numpy loads later; the baselines' subprocesses inherit it)

#: the commit whose versions of the optimised files are the reference
REFERENCE_COMMIT = "6d3895d"
#: the files the performance work touched (paths in the repository), each with the commit
#: of its reference version when that is not REFERENCE_COMMIT (the maes dynamics: after the
#: tie-tolerance change edad642, which changed results, before the performance work)
OPTIMISED: dict[str, str | None] = {
    "plugins/bayesarb_kinematic": None,
    "plugins/bayesarb_khepera": None,
    "plugins/bayesarb_maes/dynamics.py": "edad642",
    "framework/bayesarb/control.py": None,
    "framework/bayesarb/bayesnet.py": None,
}
#: the loop's files at 02cd873, before they lost their Python-float twins:
#: ``git archive 02cd873 <the paths of OPTIMISED> | gzip -n``
FROZEN = REPO / "benchmarks" / "frozen" / "loop-02cd873.tar.gz"
PIECES = ("sensors", "perception", "inference+beta", "behavior network", "world step", "loop")


#: what times a tick (``--clock``): the wall clock, or this thread's CPU time
CLOCKS = {"wall": time.perf_counter, "cpu": time.thread_time}
_clock = CLOCKS["wall"]


def _timed(fn: Any, acc: dict[str, float], key: str) -> Any:
    clock = _clock

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        try:
            return fn(*args, **kwargs)
        finally:
            acc[key] += clock() - t0

    return wrapper


def measure(scenario_path: str, trials: int, repeats: int) -> dict[str, Any]:
    """Ticks/s of both arms (per seed the best of ``repeats``) and the per-piece µs per tick."""
    import bayesarb.control as control
    from bayesarb.control import Controller
    from bayesarb.experiment import trial_seeds
    from bayesarb.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    seeds = trial_seeds(scenario.seed, trials)
    out: dict[str, Any] = {"arms": {}}
    arms = ("baseline", "proposed")
    controllers = {arm: Controller(scenario, arm) for arm in arms}
    for controller in controllers.values():
        controller.run(seeds[0])  # warm up: plans, caches, first-call costs
    # the arms take turns seed by seed, so that a change in the machine's load hits both
    # alike; per arm and seed the fastest pass counts
    per_seed = {arm: [float("inf")] * len(seeds) for arm in arms}
    ticks = dict.fromkeys(arms, 0)
    outcomes: dict[str, list[str]] = {arm: [] for arm in arms}
    for _ in range(repeats):
        ticks = dict.fromkeys(arms, 0)
        outcomes = {arm: [] for arm in arms}
        for i, s in enumerate(seeds):
            for arm, controller in controllers.items():
                start = _clock()
                summary = controller.run(s).summary
                per_seed[arm][i] = min(per_seed[arm][i], _clock() - start)
                ticks[arm] += summary["ticks"]
                outcomes[arm].append(summary["outcome"])
    for arm, controller in controllers.items():
        best = sum(per_seed[arm])
        # the same episodes with a timer around each piece
        acc = dict.fromkeys(PIECES, 0.0)
        world = controller.make_world()
        saved = {"step": world.step, "network": controller.network.step, "perceive": controller.perception.perceive,
                 "bias": control.compute_bias}
        reads = {name: sensor.read for name, sensor in controller.sensors.items()}
        world.step = _timed(world.step, acc, "world step")
        controller.network.step = _timed(controller.network.step, acc, "behavior network")
        controller.perception.perceive = _timed(controller.perception.perceive, acc, "perception")
        for sensor in controller.sensors.values():
            sensor.read = _timed(sensor.read, acc, "sensors")
        control.compute_bias = _timed(control.compute_bias, acc, "inference+beta")
        # the engine's answers: every posterior (a traced tick), or only those β reads
        queries = [q for q in ("posteriors", "marginals") if hasattr(controller.engine, q)]
        for q in queries:
            setattr(controller.engine, q, _timed(getattr(controller.engine, q), acc, "inference+beta"))
        start = _clock()
        for s in seeds:
            controller.run(s)
        total = _clock() - start
        # undo the timers
        del world.step, controller.network.step, controller.perception.perceive
        for sensor in controller.sensors.values():
            del sensor.read
        control.compute_bias = saved["bias"]
        for q in queries:
            delattr(controller.engine, q)
        acc["loop"] = total - sum(v for k, v in acc.items() if k != "loop")
        controller.close()
        out["arms"][arm] = {
            "ticks": ticks[arm],
            "seconds": best,
            "seed_seconds": per_seed[arm],
            "ticks_per_s": ticks[arm] / best,
            "us_per_tick": {k: 1e6 * v / ticks[arm] for k, v in acc.items()},
            "outcomes": outcomes[arm],
        }
    both_ticks = sum(a["ticks"] for a in out["arms"].values())
    both_s = sum(a["seconds"] for a in out["arms"].values())
    out["both"] = {"ticks": both_ticks, "seconds": both_s, "ticks_per_s": both_ticks / both_s}
    return out


def reference_tree(commit: str | None, dest: Path) -> Path:
    """The current ``framework`` and ``plugins`` with the optimised files as at ``commit``
    (``None``: as in :data:`FROZEN`)."""
    for top in ("framework", "plugins"):
        shutil.copytree(REPO / top, dest / top, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for path in OPTIMISED:
        target = dest / path
        if target.is_dir():
            shutil.rmtree(target)
        else:
            target.unlink(missing_ok=True)
    if commit is None:
        subprocess.run(["tar", "-xzf", str(FROZEN), "-C", str(dest)], check=True)
        return dest
    for path, own in OPTIMISED.items():
        at = own if own is not None and commit == REFERENCE_COMMIT else commit
        archive = subprocess.run(["git", "archive", at, path], cwd=REPO, capture_output=True, check=True).stdout
        subprocess.run(["tar", "-x", "-C", str(dest)], input=archive, check=True)
    return dest


def _shim_old_model() -> None:
    """A baseline's ``bayesnet.py`` may predate temporal networks, while the exact engine
    (the current one in every tree) asks its model for ``temporal``: for such a model,
    which has no carried nodes, that is ``None``, as a static network's is today."""
    import bayesarb.bayesnet as bn

    if not hasattr(bn.BayesianNetwork, "temporal"):
        bn.BayesianNetwork.temporal = None  # type: ignore[attr-defined]


def measure_tree(root: Path, scenario: str, trials: int, repeats: int) -> dict[str, Any] | None:
    """:func:`measure` on a :func:`reference_tree`, in a subprocess; ``None`` if it fails."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(root / "framework"), str(root / "plugins")]))
    cmd = [sys.executable, __file__, "--measure-only", "--scenario", scenario, "--trials", str(trials),
           "--repeats", str(repeats), "--expect-root", str(root), "--clock", _clock_name()]
    proc = subprocess.run(cmd, cwd=REPO, env=env, capture_output=True, text=True)
    if proc.returncode != 0:
        print(f"(baseline run failed: {proc.stderr.strip()[-400:]})")
        return None
    return json.loads(proc.stdout)


def _clock_name() -> str:
    return next(name for name, clock in CLOCKS.items() if clock is _clock)


def _keep_best(best: dict[str, Any] | None, new: dict[str, Any] | None) -> dict[str, Any] | None:
    """Per arm and seed, the faster of two measurements (the per-piece figures of the
    faster in all)."""
    if best is None or new is None:
        return new if best is None else best
    arms = {}
    for arm in best["arms"]:
        a, b = best["arms"][arm], new["arms"][arm]
        seeds = [min(x, y) for x, y in zip(a["seed_seconds"], b["seed_seconds"])]
        arms[arm] = {**min(a, b, key=lambda m: m["seconds"]), "seed_seconds": seeds, "seconds": sum(seeds),
                     "ticks_per_s": a["ticks"] / sum(seeds)}
    ticks = sum(a["ticks"] for a in arms.values())
    seconds = sum(a["seconds"] for a in arms.values())
    return {"arms": arms, "both": {"ticks": ticks, "seconds": seconds, "ticks_per_s": ticks / seconds}}


def timed_compare(scenario: str, trials: int, jobs: int) -> tuple[float, str]:
    exe = Path(sys.executable).with_name("bayesarb")
    cmd = [str(exe), "compare", scenario, "--trials", str(trials), "--jobs", str(jobs), "--no-progress", "--json"]
    start = time.perf_counter()
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.strip()}")
    return wall, proc.stdout


def _row(name: str, m: dict[str, Any], baselines: list[dict[str, Any]]) -> str:
    line = f"| {name:<9} | {m['ticks']:>6,} | {m['ticks_per_s']:>8,.0f} | {1e6 / m['ticks_per_s']:>7.0f} |"
    for base in baselines:
        line += f" {base['ticks_per_s']:>9,.0f} | {m['ticks_per_s'] / base['ticks_per_s']:>5.2f}x |"
    return line


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/paper.yaml")
    ap.add_argument("--trials", type=int, default=20, help="seeds per arm for the tick rate (default 20)")
    ap.add_argument("--repeats", type=int, default=1, help="timed passes per round (default 1)")
    ap.add_argument("--rounds", type=int, default=3,
                    help="rounds, each measuring every tree in turn; per tree the best counts (default 3)")
    ap.add_argument("--reference", default=REFERENCE_COMMIT, help="commit of the reference implementation")
    ap.add_argument("--no-reference", action="store_true", help="skip the reference run")
    ap.add_argument("--no-frozen", action="store_true", help="skip the frozen copy's run")
    ap.add_argument("--compare-trials", type=int, default=60)
    ap.add_argument("--no-compare", action="store_true", help="skip timing `bayesarb compare`")
    ap.add_argument("--clock", choices=sorted(CLOCKS), default="wall",
                    help="time ticks by the wall clock (default) or by this thread's CPU time (a shared machine)")
    ap.add_argument("--measure-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--expect-root", help=argparse.SUPPRESS)
    args = ap.parse_args()
    global _clock
    _clock = CLOCKS[args.clock]

    if args.measure_only:
        import bayesarb.control

        if args.expect_root and not Path(bayesarb.control.__file__).resolve().is_relative_to(Path(args.expect_root)):
            sys.exit(f"reference tree not on the path: bayesarb.control is {bayesarb.control.__file__}")
        _shim_old_model()
        print(json.dumps(measure(args.scenario, args.trials, args.repeats)))
        return 0

    os.chdir(REPO)
    import numpy

    print(f"scenario {args.scenario}, {args.trials} seeds per arm, untraced, one core, {args.clock} clock; "
          f"numpy {numpy.__version__}, python {sys.version.split()[0]}, load average {os.getloadavg()[0]:.2f}")
    # every tree is measured once per round, in turn, so that a change in the machine's
    # load during the run hits all of them alike; the best of the rounds counts
    with tempfile.TemporaryDirectory(prefix="bayesarb-ref-") as tmp:
        roots: dict[str, Path] = {}
        wanted = ([] if args.no_frozen else [("frozen 02cd873", None)]) + \
            ([] if args.no_reference else [(f"ref {args.reference[:7]}", args.reference)])
        for label, commit in wanted:
            try:
                roots[label] = reference_tree(commit, Path(tmp) / label.replace(" ", "-"))
            except (subprocess.CalledProcessError, FileNotFoundError) as exc:
                print(f"(no {label} baseline: cannot read {commit or FROZEN}: {exc})")
        cur: dict[str, Any] | None = None
        found: dict[str, dict[str, Any] | None] = dict.fromkeys(roots)
        for _ in range(max(1, args.rounds)):
            cur = _keep_best(cur, measure(args.scenario, args.trials, args.repeats))
            for label, root in roots.items():
                found[label] = _keep_best(found[label], measure_tree(root, args.scenario, args.trials, args.repeats))
    assert cur is not None
    bases = {label: base for label, base in found.items() if base is not None}
    for label, base in bases.items():
        for arm in cur["arms"]:
            if cur["arms"][arm]["outcomes"] != base["arms"][arm]["outcomes"] or \
                    cur["arms"][arm]["ticks"] != base["arms"][arm]["ticks"]:
                print(f"WARNING: the {arm} arm's outcomes differ from the {label} run's")
    print()
    head = "| arm       |  ticks |  ticks/s | µs/tick |"
    rule = "|-----------|-------:|---------:|--------:|"
    for label in bases:
        head += f" {label:>9} | ratio |"
        rule += "-" * (max(9, len(label)) + 1) + ":|------:|"
    print(head)
    print(rule)
    for arm in ("baseline", "proposed"):
        print(_row(arm, cur["arms"][arm], [b["arms"][arm] for b in bases.values()]))
    print(_row("both", cur["both"], [b["both"] for b in bases.values()]))
    print()
    print("µs per tick by piece (timers on; 'loop' = the rest of the tick):")
    print()
    head = "| piece            | baseline | proposed |"
    rule = "|------------------|---------:|---------:|"
    for label in bases:
        head += f" {label} baseline | {label} proposed |"
        rule += "-" * (len(label) + 10) + ":|" + "-" * (len(label) + 10) + ":|"
    print(head)
    print(rule)
    for piece in PIECES:
        line = f"| {piece:<16} |"
        for arm in ("baseline", "proposed"):
            line += f" {cur['arms'][arm]['us_per_tick'][piece]:>8.1f} |"
        for label, base in bases.items():
            for arm in ("baseline", "proposed"):
                line += f" {base['arms'][arm]['us_per_tick'][piece]:>{len(label) + 9}.1f} |"
        print(line)

    if not args.no_compare:
        print()
        print(f"bayesarb compare {args.scenario} --trials {args.compare_trials} --no-progress (both arms):")
        print()
        print("| --jobs | wall s |")
        print("|-------:|-------:|")
        outs = []
        for jobs in (1, 2):
            wall, stdout = timed_compare(args.scenario, args.compare_trials, jobs)
            outs.append(stdout)
            print(f"| {jobs:>6} | {wall:>6.1f} |")
        if outs[0] != outs[1]:
            print("WARNING: --jobs 1 and --jobs 2 printed different results")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
