"""Trials and their statistics: the paper's comparison (DESIGN §7).

A *trial* is (scenario, arm, seed). Every arm runs on the same seeds (trial *k* of every
arm starts from the same layout), so every difference between them comes from the arms. Trials are spread over worker processes;
each worker builds one :class:`~bayesarb.control.Controller` per arm the first time it
needs it and reuses it for every later trial of that arm. Results come back re-ordered
by (arm, trial index), so the output is the same whatever the number of processes.

Statistics per arm: success, collision and time-out rates with 95% Wilson score
intervals, mean time to goal over the successes, mean path length, mean minimum
clearance, collisions broken down by what was hit. Between the arms: Fisher's exact test
(two-sided) on the success counts, of every arm against a reference arm, with Holm's
adjustment for the number of tests.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import traceback
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import BayesarbError, InputError
from .scenario import Scenario

__all__ = [
    "ARMS",
    "TrialResult",
    "TrialFailed",
    "trial_seeds",
    "make_controller",
    "run_trials",
    "wilson_interval",
    "holm_adjust",
    "fisher_exact_p",
    "collision_category",
    "arm_statistics",
    "compare_statistics",
]

ARMS: tuple[str, ...] = ("baseline", "proposed")

_SEED_MASK = 0x7FFFFFFF  # seeds stay non-negative 31-bit integers, valid for ``--seed`` anywhere


@dataclass
class TrialResult:
    """One finished trial: its arm, its index among the trials, its seed, the episode
    summary (as :class:`~bayesarb.control.EpisodeResult` gives it) and, when asked for,
    the per-tick trace."""

    arm: str
    index: int
    seed: int
    summary: dict[str, Any]
    trace: list[dict[str, Any]] | None = None

    def to_json(self) -> dict[str, Any]:
        """The ``trials.jsonl`` line: arm, seed and the episode summary."""
        return {"arm": self.arm, "seed": self.seed, "index": self.index, "summary": self.summary}


class TrialFailed(BayesarbError):
    """A trial raised an error that is not bad input (a bug in a plugin, say).

    The message names the arm and the seed, so ``bayesarb run SCENARIO --arm A --seed S``
    reproduces it on its own.
    """

    exit_code = 1

    def __init__(self, arm: str, seed: int, message: str, details: str = "") -> None:
        self.arm = arm
        self.seed = seed
        self.details = details
        super().__init__(f"trial failed (arm {arm}, seed {seed}): {message}")


# -- seeds ------------------------------------------------------------------------------


def trial_seeds(base_seed: int, n: int) -> list[int]:
    """The seeds of ``n`` trials derived from ``base_seed``; both arms use the same list.

    Derivation: the 32-bit words of ``numpy.random.SeedSequence(base_seed).generate_state``,
    masked to 31 bits, in order, skipping repeats. Two properties follow: the list is a
    prefix of the one for more trials (60 trials are the first 60 of 200), and nearby
    base seeds give unrelated trials (base 0 and base 1 share none, unlike ``base + i``).
    Each seed is a plain integer that ``bayesarb run --seed`` accepts, to replay one trial.
    """
    if int(base_seed) < 0:
        raise InputError(f"the seed must be a non-negative integer, got {base_seed}", key_path="seed")
    if int(n) < 0:
        raise InputError(f"the number of trials must be non-negative, got {n}", key_path="trials")
    n = int(n)
    words = max(n, 1)
    while True:
        state = np.random.SeedSequence(int(base_seed)).generate_state(words, dtype=np.uint32)
        seeds: list[int] = []
        seen: set[int] = set()
        for w in state:
            s = int(w) & _SEED_MASK
            if s not in seen:
                seen.add(s)
                seeds.append(s)
                if len(seeds) == n:
                    return seeds
        if n == 0:
            return []
        words *= 2  # a repeat was skipped (about once in 10^9 draws): draw more words


# -- running trials ---------------------------------------------------------------------

Task = tuple[str, int, int, bool, bool]  # (arm, index, seed, with trace, with ground truth in the trace)

_WORKER: dict[str, Any] = {}


def make_controller(scenario: Scenario, arm: str) -> Any:
    """What runs one arm's trials (:func:`bayesarb.arms.build_arm`: a registered or a
    scenario-defined arm)."""
    from .arms import build_arm  # imported here: the arms pull in the plugin host

    return build_arm(scenario, arm)


# the factory ``run_trials`` and ``bayesarb explain`` use by default; tests replace it
_default_factory = make_controller


def _worker_init(scenario: Scenario, factory: Callable[[Scenario, str], Any] | None,
                 one_thread: bool = False) -> None:
    if one_thread:
        # n workers on n cores: a multi-threaded BLAS in every worker would only oversubscribe
        try:
            from threadpoolctl import threadpool_limits

            threadpool_limits(1)
        except ImportError:  # optional: without it the workers keep the BLAS default
            pass
    _WORKER.clear()
    _WORKER.update(scenario=scenario, factory=factory or _default_factory, controllers={})
    try:
        from multiprocessing.util import Finalize

        Finalize(None, _close_controllers, exitpriority=10)  # close worlds (a physics client) at worker exit
    except Exception:  # pragma: no cover - a platform without it just skips the tidy-up
        pass


def _close_controllers() -> None:
    for c in _WORKER.get("controllers", {}).values():
        close = getattr(c, "close", None)
        if close is not None:
            try:
                close()
            except Exception:  # noqa: BLE001 - tidy-up at exit must not mask results
                pass
    _WORKER.get("controllers", {}).clear()


def _run_chunk(tasks: Sequence[Task]) -> tuple[list[TrialResult], dict[str, Any] | None]:
    """Run ``tasks`` with this process's controllers; stop at the first error.

    Returns the finished results and, on an error, a picklable description of it (an
    exception itself may not survive pickling between processes).
    """
    results: list[TrialResult] = []
    controllers = _WORKER["controllers"]
    for arm, index, seed, want_trace, want_truth in tasks:
        try:
            controller = controllers.get(arm)
            if controller is None:
                controller = controllers[arm] = _WORKER["factory"](_WORKER["scenario"], arm)
            episode = controller.run(seed, trace=want_trace, truth=want_truth)
        except Exception as exc:  # noqa: BLE001 - reported with arm and seed by the parent
            return results, {
                "arm": arm,
                "seed": seed,
                "type": type(exc).__name__,
                "message": str(exc),
                "input_error": isinstance(exc, InputError),
                "traceback": traceback.format_exc(),
            }
        results.append(TrialResult(arm, index, int(seed), dict(episode.summary),
                                   list(episode.trace) if want_trace else None))
    return results, None


def _raise_trial_error(err: Mapping[str, Any]) -> None:
    if err["input_error"]:
        # bad input (an unknown engine, a model problem): the message already names the
        # file and key path; it is the same for every trial, so say it plainly (exit 2)
        raise InputError(err["message"])
    raise TrialFailed(err["arm"], err["seed"], f"{err['type']}: {err['message']}", err["traceback"])


def _prewarm(scenario: Scenario) -> None:
    """Load the plugins and modules a controller needs once, in this process, before the
    workers fork: they inherit them instead of importing everything again each. Building
    the baseline controller does it (and reports bad input before any worker starts); the
    other arms' engines are built in the workers, so no inference library's threads
    exist in this process when it forks."""
    _default_factory(scenario, "baseline").close()


def _mp_context() -> Any:
    # fork shares the loaded plugins and models with the workers at no cost; elsewhere
    # (no fork on the platform) the default start method is used
    if "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context()


def run_trials(
    scenario: Scenario,
    arms: Sequence[str] = ARMS,
    trials: int = 60,
    seed: int | None = None,
    jobs: int | None = 1,
    progress: bool = False,
    trace_trials: int = 0,
    on_result: Callable[[TrialResult], None] | None = None,
    controller_factory: Callable[[Scenario, str], Any] | None = None,
    truth: bool = False,
) -> list[TrialResult]:
    """Run ``trials`` seeded trials of every arm; return them ordered by (arm, index).

    ``seed`` is the base seed (default: the scenario's); :func:`trial_seeds` derives the
    trials' seeds, the same for every arm. ``jobs`` worker processes share the trials in
    chunks (``None`` = every core; ``1`` runs in this process). The first
    ``trace_trials`` trials of every arm also return their per-tick trace (the same
    starts in both arms, for plots). ``on_result`` is called in this process with each
    result as it arrives (completion order), so a caller can save finished trials before
    a later one fails. ``controller_factory(scenario, arm)`` builds what runs an episode
    (default: :class:`~bayesarb.control.Controller`); tests pass fakes. ``truth`` adds the
    world's ground truth to every row of those traces.

    A trial that raises stops the run: bad input becomes :class:`InputError`, anything
    else :class:`TrialFailed` naming the arm and seed.
    """
    arms = list(arms)
    from .arms import check_arms  # the registry of arms needs the plugin host

    check_arms(scenario, arms)
    if int(trials) < 1:
        raise InputError(f"--trials must be at least 1, got {trials}", key_path="trials")
    if jobs is not None and int(jobs) < 1:
        raise InputError(f"--jobs must be at least 1, got {jobs}", key_path="jobs")
    base = scenario.seed if seed is None else int(seed)
    seeds = trial_seeds(base, int(trials))
    # interleaved (trial, arm) order: every chunk holds both arms, so the workers stay balanced
    tasks: list[Task] = [(arm, i, s, i < trace_trials, truth and i < trace_trials)
                         for i, s in enumerate(seeds) for arm in arms]
    n_jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    n_jobs = max(1, min(n_jobs, len(tasks)))

    bar = _progress_bar(len(tasks), progress, f"{scenario.name}: {', '.join(arms)}")
    done: list[TrialResult] = []

    def deliver(batch: Iterable[TrialResult]) -> None:
        for r in batch:
            done.append(r)
            if on_result is not None:
                on_result(r)
            if bar is not None:
                bar.update(1)

    try:
        if n_jobs == 1:
            _worker_init(scenario, controller_factory)
            try:
                for task in tasks:
                    batch, err = _run_chunk([task])
                    deliver(batch)
                    if err is not None:
                        _raise_trial_error(err)
            finally:
                _close_controllers()
        else:
            # small chunks (about 8 per worker) keep the load even when episodes differ in length
            size = max(1, math.ceil(len(tasks) / (n_jobs * 8)))
            chunks = [tasks[k:k + size] for k in range(0, len(tasks), size)]
            ctx = _mp_context()
            if controller_factory is None and ctx.get_start_method() == "fork":
                _prewarm(scenario)
            with ProcessPoolExecutor(max_workers=n_jobs, mp_context=ctx, initializer=_worker_init,
                                     initargs=(scenario, controller_factory, True)) as pool:
                pending: set[Future] = {pool.submit(_run_chunk, c) for c in chunks}
                first_error: dict[str, Any] | None = None
                try:
                    while pending:
                        finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                        for fut in finished:
                            if fut.cancelled():
                                continue
                            batch, err = fut.result()
                            deliver(batch)
                            if err is not None and first_error is None:
                                # stop: queued chunks are dropped, chunks already running
                                # finish and are delivered, so no finished trial is lost
                                first_error = err
                                for other in pending:
                                    other.cancel()
                except BaseException:
                    for fut in pending:
                        fut.cancel()
                    raise
                if first_error is not None:
                    _raise_trial_error(first_error)
    finally:
        if bar is not None:
            bar.close()
    order = {arm: k for k, arm in enumerate(arms)}
    return sorted(done, key=lambda r: (order[r.arm], r.index))


def _progress_bar(total: int, enabled: bool, label: str) -> Any:
    if not enabled:
        return None
    import sys

    from tqdm import tqdm

    # disable=None turns the bar off by itself when stderr is not a terminal
    return tqdm(total=total, desc=f"{label}", unit="trial", file=sys.stderr, disable=None, leave=False)


# -- statistics -------------------------------------------------------------------------


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval for a binomial proportion (scipy's
    ``binomtest(k, n).proportion_ci(method="wilson")``, without continuity correction).

    With p̂ = k/n and z the two-sided normal quantile::

        centre    = (p̂ + z²/(2n)) / (1 + z²/n)
        half-width = z / (1 + z²/n) · sqrt(p̂(1 − p̂)/n + z²/(4n²))

    Unlike the normal (Wald) interval it stays inside [0, 1] and is sensible at k = 0
    or k = n, which matters at the success rates this experiment produces. ``n = 0``
    gives the uninformative (0, 1).
    """
    k, n = int(successes), int(n)
    if n < 0 or k < 0 or k > n:
        raise ValueError(f"need 0 <= successes <= n, got {k} of {n}")
    if n == 0:
        return (0.0, 1.0)
    from scipy.stats import binomtest  # scipy.stats takes a while to import: only when used

    ci = binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    lo = 0.0 if k == 0 else max(0.0, float(ci.low))  # exactly 0 (and 1 below), not 1e-17 off
    hi = 1.0 if k == n else min(1.0, float(ci.high))
    return (lo, hi)


def holm_adjust(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of ``m`` p-values (family-wise error rate).

    Sorted ascending, p₍ᵢ₎ becomes max over j ≤ i of min(1, (m − j + 1) · p₍ⱼ₎); the
    adjusted values come back in the input's order. Rejecting where the adjusted p is
    below α controls the chance of any false rejection at α.
    """
    m = len(pvalues)
    order = sorted(range(m), key=lambda i: pvalues[i])
    out = [1.0] * m
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * float(pvalues[i])))
        out[i] = running
    return out


def fisher_exact_p(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-sided p of Fisher's exact test on the 2×2 table [[k1, n1−k1], [k2, n2−k2]].

    The probability, under the hypergeometric law with the margins fixed, of every table
    no more likely than the observed one (scipy's definition of two-sided).
    """
    from scipy.stats import fisher_exact  # scipy.stats takes a while to import: only when used

    if n1 == 0 or n2 == 0:
        return 1.0
    _, p = fisher_exact([[int(k1), int(n1 - k1)], [int(k2), int(n2 - k2)]], alternative="two-sided")
    return float(min(1.0, p))


def collision_category(collided_with: str | None, moving: Iterable[str] = ()) -> str:
    """What a collision hit, as the paper counts it: ``walls``, ``cylinders``,
    ``moving_robots`` or ``other``.

    Worlds name what was hit ``"wall:north"``, ``"cylinder2"`` / ``"cylinder:2"``, and a
    moving obstacle by its scenario name (``moving``, e.g. ``"obstacle1"``) or as
    ``"robot:obstacle1"``.
    """
    other = collided_with or ""
    kind = other.split(":", 1)[0]
    if other in set(moving) or kind == "robot":
        return "moving_robots"
    if kind.startswith("wall"):
        return "walls"
    if kind.startswith("cylinder"):
        return "cylinders"
    return "other"


def _mean(values: Sequence[float]) -> float | None:
    return round(float(np.mean(values)), 6) if values else None


def arm_statistics(summaries: Sequence[Mapping[str, Any]], moving: Iterable[str] = ()) -> dict[str, Any]:
    """The ARM block of ``compare`` for one arm's episode summaries.

    Rates are fractions of all trials; ``mean_time_to_goal_s`` is over the successes
    only (``None`` when there are none); ``collisions_by`` counts collisions by what was
    hit (:func:`collision_category`; ``moving`` = the moving obstacles' names).
    """
    moving = set(moving)
    n = len(summaries)
    outcomes = [s["outcome"] for s in summaries]
    k_success = outcomes.count("success")
    k_collision = outcomes.count("collision")
    k_timeout = outcomes.count("timeout")
    by = {"walls": 0, "cylinders": 0, "moving_robots": 0, "other": 0}
    for s in summaries:
        if s["outcome"] == "collision":
            by[collision_category(s.get("collided_with"), moving)] += 1
    behaviors: dict[str, int] = {}
    for s in summaries:
        for name, count in (s.get("behaviors") or {}).items():
            behaviors[name] = behaviors.get(name, 0) + int(count)
    clearances = [float(s["min_clearance_m"]) for s in summaries if s.get("min_clearance_m") is not None]

    def rate(k: int) -> float:
        return round(k / n, 6) if n else 0.0

    def ci(k: int) -> list[float]:
        return [round(v, 6) for v in wilson_interval(k, n)]

    return {
        "success_rate": rate(k_success),
        "ci95": ci(k_success),
        "collision_rate": rate(k_collision),
        "collision_ci95": ci(k_collision),
        "timeout_rate": rate(k_timeout),
        "timeout_ci95": ci(k_timeout),
        "mean_time_to_goal_s": _mean([float(s["time_s"]) for s in summaries if s["outcome"] == "success"]),
        "trials": n,
        "successes": k_success,
        "collisions": k_collision,
        "timeouts": k_timeout,
        "collisions_by": by,
        "mean_path_length_m": _mean([float(s["path_length_m"]) for s in summaries]),
        "mean_min_clearance_m": _mean(clearances),
        "mean_avoidances": _mean([float(s.get("avoidances", 0)) for s in summaries]),
        "behavior_ticks": dict(sorted(behaviors.items())),
    }


def compare_statistics(results: Sequence[TrialResult], arms: Sequence[str] = ARMS,
                       moving: Iterable[str] = (), reference: str | None = None) -> dict[str, Any]:
    """Per-arm statistics and Fisher's exact tests between the arms.

    ``arms`` maps each arm to :func:`arm_statistics`. ``fisher_p`` is baseline against
    proposed, unadjusted, when both ran (the paper's comparison; ``None`` otherwise).
    ``pairwise`` tests every other arm against ``reference`` (default: ``baseline`` if it
    ran, else the first arm) on the success counts, with Holm's adjustment over those
    tests (``p_holm``) and the difference in success rate (``arm − reference``).
    """
    moving = list(moving)
    arms = list(arms)
    per_arm = {arm: arm_statistics([r.summary for r in results if r.arm == arm], moving) for arm in arms}

    def fisher(a: str, b: str) -> float:
        x, y = per_arm[a], per_arm[b]
        return fisher_exact_p(x["successes"], x["trials"], y["successes"], y["trials"])

    p = fisher("baseline", "proposed") if "baseline" in per_arm and "proposed" in per_arm else None
    if reference is None:
        reference = "baseline" if "baseline" in per_arm else (arms[0] if arms else None)
    others = [a for a in arms if a != reference]
    raw = [fisher(a, reference) for a in others]  # type: ignore[arg-type]
    adjusted = holm_adjust(raw)
    pairwise = [{"arm": a, "reference": reference,
                 "difference": round(per_arm[a]["success_rate"] - per_arm[reference]["success_rate"], 6),  # type: ignore[index]
                 "fisher_p": pr, "p_holm": ph} for a, pr, ph in zip(others, raw, adjusted)]
    return {"arms": per_arm, "fisher_p": p, "reference": reference, "pairwise": pairwise}
