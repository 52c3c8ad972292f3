"""Parameter sweeps: a scenario, arms and trials at every point of a grid or of random samples.

A sweep file (YAML, ``docs/sweeps.md``)::

    scenario: ../scenarios/head_on.yaml     # relative to the sweep file
    arms: [baseline, proposed]              # registered or scenario-defined (default: these two)
    reference: baseline                     # the arm the others are tested against (default: baseline, else the first)
    trials: 20                              # per point and arm
    seed: 7
    grid:                                   # every combination, first key slowest
      noise: [0.0, 0.05, 0.1]
      moving_obstacles[0].speed: {from: 0.02, to: 0.1, num: 5}
      static_obstacles.count: {from: 0, to: 6, step: 2}
    # or, instead of grid:
    random:
      samples: 30
      ranges:
        controller.parameters.theta: {from: 10, to: 40}
        static_obstacles.count: {from: 0, to: 6, integer: true}

Any scenario key can be varied by its path. Every point's scenario is built and
validated before a trial runs; an error names the sweep file, the key path under
``grid``/``random.ranges`` and the value.

Seeds: point ``i`` gets the base seed ``point_seed(seed, i)`` and its trials the seeds
:func:`bayesarb.experiment.trial_seeds` derives from it; every arm of a point runs on
the same seeds, so arms are compared on the same starts.

A results folder holds ``sweep.json`` (the normalised sweep, its points and its hash),
``trials.jsonl`` (one line per trial, appended and flushed as each ends) and, once every
trial is recorded, ``summary.json``. See :class:`SweepFolder` for resuming.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import re
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from . import results as results_folder
from .errors import InputError, format_key_path
from .executors import Job, Trial, TrialOutcome
from .fileio import atomic_write_json, load_yaml, mark_complete, regular_file, symlink_loop
from .kinds import KIND_SCENARIO, KIND_SWEEP, refuse_other_kind
from .limits import limit, path_problem
from .scenario import (MAX_SEED, Bool, Int, Num, Scenario, _is_union_tag, _printable_name, _pydantic_message,
                       scenario_from_dict)

__all__ = [
    "SweepError",
    "SweepPlan",
    "Point",
    "SweepFolder",
    "load_sweep",
    "parse_key_path",
    "set_key_path",
    "point_seed",
    "summarize",
    "trial_record",
    "FORMAT",
]

FORMAT = "bayesarb-sweep/1"
#: at most this many values in one range (the sweep's points are limited by "sweep points")
MAX_RANGE_VALUES = 1_000_000
#: trials.jsonl is fsync'ed at most this often (a flush after every trial survives a
#: killed process; the fsync bounds what a power loss or reboot can take)
FSYNC_EVERY_S = 1.0


class SweepError(InputError):
    """A sweep file is invalid, or a results folder does not belong to it."""


# -- the file ---------------------------------------------------------------------------------


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, populate_by_name=True)


class RangeSpec(_Strict):
    """``{from, to}`` plus ``num`` (evenly spaced, both ends included) or ``step`` for a
    grid; for random samples, uniform in [from, to] (``integer: true``: whole numbers)."""

    from_: Num = Field(alias="from")
    to: Num
    num: Int | None = Field(None, ge=1, le=MAX_RANGE_VALUES)
    step: Num | None = Field(None, gt=0)
    integer: Bool = False

    @model_validator(mode="after")
    def _check(self) -> "RangeSpec":
        for name in ("from_", "to", "step"):
            v = getattr(self, name)
            if v is not None and not math.isfinite(v):
                raise ValueError(f"'{name.rstrip('_')}' must be a finite number, got {v}")
        if self.to < self.from_:
            raise ValueError(f"'to' ({self.to}) is below 'from' ({self.from_})")
        if self.num is not None and self.step is not None:
            raise ValueError("give 'num' or 'step', not both")
        if self.step is not None and (self.to - self.from_) / self.step + 1 > MAX_RANGE_VALUES:
            raise ValueError(f"more than {MAX_RANGE_VALUES} values from 'from' to 'to' by 'step'")
        if self.integer and (self.from_ != int(self.from_) or self.to != int(self.to)):
            raise ValueError("'from' and 'to' must be whole numbers with integer: true")
        return self


GridValues = list[Any] | RangeSpec


class RandomSpec(_Strict):
    samples: Int = Field(ge=1)
    ranges: dict[str, GridValues] = Field(min_length=1)


class SweepFile(_Strict):
    name: str | None = None
    description: str = ""
    scenario: Path
    arms: list[str] | None = Field(None, min_length=1)
    reference: str | None = None
    trials: Int = Field(ge=1)
    seed: Int = Field(0, ge=0, le=MAX_SEED)
    grid: dict[str, GridValues] | None = Field(None, min_length=1)
    random: RandomSpec | None = None

    @field_validator("name")
    @classmethod
    def _printable(cls, v: str | None) -> str | None:  # it names the summary and the figures
        return None if v is None else _printable_name(v)

    @model_validator(mode="after")
    def _one_kind(self) -> "SweepFile":
        if (self.grid is None) == (self.random is None):
            raise ValueError("give exactly one of 'grid' (every combination) and 'random' (samples from ranges)")
        return self


# -- key paths ------------------------------------------------------------------------------

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_INDEX = re.compile(r"\[(\d+)\]")


#: the scenario keys a sweep may not vary, and why
_UNSWEPT = {
    "seed": "the sweep's seed and the trials decide seeds",
    "name": "the sweep file's name names the sweep; a point is named by its values",
    "description": "it changes no trial",
    "expect": "a sweep checks no expect: block; its summary is the result",
}


def parse_key_path(path: str) -> list[str | int]:
    """``moving_obstacles[0].speed`` → ``["moving_obstacles", 0, "speed"]`` (ValueError if malformed)."""
    text = str(path)
    parts: list[str | int] = []
    pos = 0
    while pos < len(text) or not parts:
        if parts and text[pos] == "[":
            m = _INDEX.match(text, pos)
            value: str | int | None = int(m.group(1)) if m else None
        else:
            if parts:
                if text[pos] != ".":
                    m = None
                else:
                    pos += 1
            m = _NAME.match(text, pos) if not parts or text[pos - 1] == "." else None
            value = m.group(0) if m else None
        if m is None or value is None:
            raise ValueError(f"'{text}' is not a key path like noise, controller.parameters.theta or "
                             "moving_obstacles[0].speed")
        parts.append(value)
        pos = m.end()
    return parts


def set_key_path(doc: dict[str, Any], parts: Sequence[str | int], value: Any) -> None:
    """Set ``value`` at ``parts`` in a scenario document, creating missing mappings."""
    node: Any = doc
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = format_key_path(parts[:depth]) or "the scenario"
        if isinstance(part, int):
            if not isinstance(node, list):
                raise ValueError(f"{where} is not a list")
            if part >= len(node):
                raise ValueError(f"{where} has {len(node)} entr{'y' if len(node) == 1 else 'ies'}; "
                                 f"index {part} is out of range")
        elif not isinstance(node, dict):
            raise ValueError(f"{where} is not a mapping")
        if last:
            node[part] = copy.deepcopy(value)
            return
        child = node[part] if isinstance(part, int) else node.get(part)
        if child is None:
            if isinstance(parts[depth + 1], int):
                raise ValueError(f"{format_key_path(parts[:depth + 1])} is not in the scenario, so it has no "
                                 f"index {parts[depth + 1]}")
            child = node[part] = {}
        node = child


# -- seeds ------------------------------------------------------------------------------------


def point_seed(seed: int, point: int) -> int:
    """The base seed of point ``point``: the first 31-bit word of SeedSequence([seed, point])."""
    return int(np.random.SeedSequence([int(seed), int(point)]).generate_state(1, dtype=np.uint32)[0]) & 0x7FFFFFFF


# -- the plan -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Point:
    index: int
    values: dict[str, Any]
    seed: int
    seeds: tuple[int, ...]


@dataclass
class SweepPlan:
    """A validated sweep: its points, their scenarios and every trial."""

    file: Path
    spec: SweepFile
    scenario_file: Path
    arms: list[str]
    reference: str
    parameters: list[str]
    points: list[Point]
    scenarios: dict[int, Scenario]
    hash: str
    normalised: dict[str, Any] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.spec.name or self.file.stem

    def trials(self) -> list[Trial]:
        """Every trial, point by point, each trial index with all arms next to each other."""
        return [Trial(p.index, arm, k, s) for p in self.points for k, s in enumerate(p.seeds) for arm in self.arms]

    @property
    def total(self) -> int:
        return len(self.points) * len(self.arms) * self.spec.trials

    def job(self, factory: Callable[[Scenario, str], Any] | None = None) -> Job:
        return Job(self.scenarios, factory, id=f"sweep-{self.hash[:16]}")

    def describe(self) -> str:
        lines = [f"sweep {self.name}: scenario {self.scenario_file}, arms {', '.join(self.arms)} "
                 f"(reference {self.reference}), {self.spec.trials} trials per point and arm, seed {self.spec.seed}",
                 f"{len(self.points)} point(s) x {len(self.arms)} arm(s) x {self.spec.trials} trial(s) = "
                 f"{self.total} trials"]
        width = max((len(p) for p in self.parameters), default=0)
        for p in self.points:
            vals = ", ".join(f"{k} = {_fmt(v)}" for k, v in p.values.items())
            lines.append(f"  point {p.index:>3}: {vals}  (seed {p.seed})")
        del width
        return "\n".join(lines)


def _fmt(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else json.dumps(v)


def _pydantic_problem(err: Mapping[str, Any]) -> str:
    if err.get("type") == "extra_forbidden":
        return "unknown key (known: name, description, scenario, arms, reference, trials, seed, grid, random; " \
               "ranges take from, to, num, step, integer)"
    return _pydantic_message(err)  # the scenario's wording, with its hints for true/false and yes/no


def _loc(loc: Iterable[Any], doc: Any) -> str:
    # pydantic names the union member it tried ('list[any]', 'RangeSpec'): not the user's key
    keep = [p for p in loc if not _is_union_tag(p)]
    return format_key_path(("from" if p == "from_" else p for p in keep), doc)


def _values(spec: GridValues, where: str, file: Path) -> list[Any]:
    if isinstance(spec, RangeSpec):
        if spec.num is not None:
            vals = [float(v) for v in np.linspace(spec.from_, spec.to, spec.num)]
        elif spec.step is not None:
            n = int(math.floor((spec.to - spec.from_) / spec.step + 1e-9)) + 1
            vals = [spec.from_ + k * spec.step for k in range(n)]
        else:
            raise SweepError("a grid range needs 'num' (how many values) or 'step'", file=file, key_path=where)
        vals = [round(v, 12) for v in vals]
        if spec.integer:
            vals = sorted({int(round(v)) for v in vals})
        return vals
    if not spec:
        raise SweepError("an empty list of values", file=file, key_path=where)
    seen: dict[str, int] = {}
    for i, value in enumerate(spec):  # a repeat would run the same value as two points
        text = json.dumps(value, sort_keys=True)  # typed: 1, 1.0 and true are different values
        if text in seen:
            raise SweepError(f"the value {text} is listed twice (first at [{seen[text]}])",
                             file=file, key_path=f"{where}[{i}]")
        seen[text] = i
    return list(spec)


def _random_points(spec: RandomSpec, seed: int, file: Path) -> list[dict[str, Any]]:
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x5EEB]))
    for path, r in spec.ranges.items():
        if isinstance(r, RangeSpec) and (r.num is not None or r.step is not None):
            raise SweepError("random samples take 'from' and 'to' (and 'integer'), not 'num' or 'step'",
                             file=file, key_path=f"random.ranges.{path}")
        if isinstance(r, list) and not r:
            raise SweepError("an empty list of values", file=file, key_path=f"random.ranges.{path}")
    points = []
    for _ in range(spec.samples):
        values: dict[str, Any] = {}
        for path, r in spec.ranges.items():
            if isinstance(r, list):
                values[path] = copy.deepcopy(r[int(rng.integers(len(r)))])
            elif r.integer:
                values[path] = int(rng.integers(int(r.from_), int(r.to) + 1))
            else:
                values[path] = round(float(rng.uniform(r.from_, r.to)), 12)
        points.append(values)
    return points


def _canonical(data: Any) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)


def _file_digest(path: Path) -> str:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return "missing"


def load_sweep(path: str | os.PathLike[str]) -> SweepPlan:
    """Read and validate a sweep file and every point's scenario (raises :class:`SweepError`)."""
    from .experiment import trial_seeds

    file = Path(path)
    doc = load_yaml(file, SweepError)
    refuse_other_kind(doc, KIND_SWEEP, file, SweepError)
    if not isinstance(doc, Mapping):
        raise SweepError("a sweep file is a mapping with scenario, trials and grid or random", file=file)
    try:
        spec = SweepFile.model_validate(dict(doc))
    except ValidationError as exc:
        # a mapping given where values or a range may stand: report the range's problem,
        # not "should be a valid list"
        errors = [e for e in exc.errors() if not any(isinstance(p, str) and p.startswith("list[") for p in e["loc"])]
        errors = errors or exc.errors()
        err = errors[0]
        more = f" (and {len(errors) - 1} more problem(s))" if len(errors) > 1 else ""
        raise SweepError(_pydantic_problem(err) + more, file=file, key_path=_loc(err["loc"], doc)) from None

    scenario_file = spec.scenario if spec.scenario.is_absolute() else file.parent / spec.scenario
    unusable = path_problem(spec.scenario)
    if unusable:
        raise SweepError(unusable, file=file, key_path="scenario")
    if not scenario_file.is_file():
        found = "is a symbolic link loop" if symlink_loop(scenario_file) else "not found"
        raise SweepError(f"scenario file {found}: {scenario_file}", file=file, key_path="scenario")
    from .errors import ScenarioError

    base_doc = load_yaml(scenario_file, ScenarioError)
    refuse_other_kind(base_doc, KIND_SCENARIO, scenario_file, ScenarioError)
    base = scenario_from_dict(base_doc, file=scenario_file)  # the scenario's own errors name its file

    from .arms import DEFAULT_ARMS, DEFAULT_REFERENCE, check_arms

    arms = list(spec.arms or DEFAULT_ARMS)
    reference = spec.reference or (DEFAULT_REFERENCE if DEFAULT_REFERENCE in arms else arms[0])
    try:
        check_arms(base, arms, reference=reference, option="arms")
    except InputError as exc:
        # the arms and the reference are the sweep file's keys, whatever file defines the arms
        key = "reference" if exc.key_path == "--reference" else "arms"
        name = getattr(exc, "name", None)
        if key == "arms" and isinstance(name, str) and name in arms:
            key = f"arms[{arms.index(name)}]"
        raise SweepError(exc.problem, file=file, key_path=key) from None

    # the points, before any scenario is built (counts first: no huge lists)
    if spec.grid is not None:
        section = "grid"
        columns: dict[str, list[Any]] = {}
        count = 1
        for key, grid_values in spec.grid.items():
            columns[key] = _values(grid_values, f"grid.{key}", file)
            count *= len(columns[key])
            limit("sweep points").check(count, what="the number of grid points", file=file, key_path="grid")
        assignments = [dict(zip(columns, combo)) for combo in itertools.product(*columns.values())]
    else:
        section = "random.ranges"
        limit("sweep points").check(spec.random.samples, what="the number of samples",  # type: ignore[union-attr]
                                    file=file, key_path="random.samples")
        assignments = _random_points(spec.random, spec.seed, file)  # type: ignore[arg-type]
    total = len(assignments) * len(arms) * spec.trials
    limit("trials per sweep").check(total, what=f"{len(assignments)} points x {len(arms)} arms x {spec.trials} "
                                    "trials", file=file, key_path="trials")
    limit("trials per command").check(spec.trials, what="the number of trials per point", file=file,
                                      key_path="trials")

    parsed: dict[str, list[str | int]] = {}
    for key in assignments[0]:
        try:
            parsed[key] = parse_key_path(key)
        except ValueError as exc:
            raise SweepError(str(exc), file=file, key_path=f"{section}.{key}") from None
        why = _UNSWEPT.get(str(parsed[key][0]))
        if why is not None:
            raise SweepError(f"'{key}' cannot be swept ({why})", file=file, key_path=f"{section}.{key}")

    bn_spec = None
    scenarios: dict[int, Scenario] = {}
    points: list[Point] = []
    for i, values in enumerate(assignments):
        point_doc = copy.deepcopy(dict(base_doc))
        for key, value in values.items():
            try:
                set_key_path(point_doc, parsed[key], value)
            except ValueError as exc:
                raise SweepError(str(exc), file=file, key_path=f"{section}.{key}") from None
        try:
            scenario = scenario_from_dict(point_doc, file=scenario_file)
        except InputError as exc:
            blamed = _blame(exc, values)
            raise SweepError(f"point {i} ({_point_text(values)}): {exc.problem}"
                             + (f" [scenario key {exc.key_path}]" if exc.key_path else ""),
                             file=file, key_path=f"{section}.{blamed}" if blamed else section) from None
        if scenario.controller.parameters:
            if bn_spec is None:
                from .behaviornet import load_behavior_network

                bn_spec = load_behavior_network(base.controller.behavior_network)
            try:
                bn_spec.with_parameters(**scenario.controller.parameters)
            except InputError as exc:
                blamed = _blame(exc, values, prefix="controller.parameters.")
                raise SweepError(f"point {i} ({_point_text(values)}): {exc.problem}", file=file,
                                 key_path=f"{section}.{blamed}" if blamed else section) from None
        scenarios[i] = scenario
        s = point_seed(spec.seed, i)
        points.append(Point(i, dict(values), s, tuple(trial_seeds(s, spec.trials))))

    normalised = {
        "format": FORMAT,
        "name": spec.name or file.stem,
        "arms": arms,
        "reference": reference,
        "trials": spec.trials,
        "seed": spec.seed,
        "kind": "grid" if spec.grid is not None else "random",
        "grid": None if spec.grid is None else {k: _dump(v) for k, v in spec.grid.items()},
        "random": None if spec.random is None else {"samples": spec.random.samples,
                                                    "ranges": {k: _dump(v) for k, v in spec.random.ranges.items()}},
    }
    digest = hashlib.sha256(_canonical({
        "sweep": normalised,
        "scenario": base_doc,
        "models": {k: _file_digest(p) for k, p in (("behavior_network", base.controller.behavior_network),
                                                     ("bayesian_network", base.controller.bayesian_network))
                   if p is not None},
    }).encode()).hexdigest()
    return SweepPlan(file, spec, scenario_file.resolve(), arms, reference, list(assignments[0]), points, scenarios,
                     digest, normalised)


def _dump(v: GridValues) -> Any:
    return v.model_dump(by_alias=True, exclude_none=True) if isinstance(v, RangeSpec) else v


def _point_text(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {_fmt(v)}" for k, v in values.items())


def _blame(exc: InputError, values: Mapping[str, Any], prefix: str = "") -> str | None:
    """The swept key an error in a point's scenario is about (the longest matching path)."""
    where = prefix + exc.key_path if exc.key_path else ""
    best = None
    for key in values:
        norm = format_key_path(parse_key_path(key))
        if where == norm or where.startswith(norm + ".") or where.startswith(norm + "["):
            if best is None or len(norm) > len(best):
                best = key
    if best is None and len(values) == 1:
        best = next(iter(values))
    return best


# -- records --------------------------------------------------------------------------------


def trial_record(plan: SweepPlan, outcome: TrialOutcome) -> dict[str, Any]:
    """The ``trials.jsonl`` line of a finished trial."""
    t = outcome.trial
    rec: dict[str, Any] = {"point": t.point, "values": plan.points[t.point].values, "arm": t.arm,
                           "index": t.index, "seed": t.seed}
    if outcome.error is not None:
        rec["outcome"] = "error"
        rec["error"] = {k: outcome.error[k] for k in ("type", "message", "traceback")}
    else:
        summary = dict(outcome.summary or {})
        rec["outcome"] = summary.pop("outcome")
        rec["metrics"] = summary
    rec["duration_s"] = round(outcome.duration_s, 4)
    return rec


class _TrialMetrics(BaseModel):
    """What :func:`summarize` reads of a finished trial's ``metrics`` (a record is read
    back on ``--resume``: one that is not this is a damaged line, and its trial runs again)."""

    model_config = ConfigDict(extra="allow", strict=True)
    path_length_m: float = Field(allow_inf_nan=False)
    time_s: float = Field(allow_inf_nan=False)
    min_clearance_m: float | None = Field(default=None, allow_inf_nan=False)
    avoidances: float = Field(default=0, allow_inf_nan=False)
    collided_with: str | None = None
    behaviors: dict[str, int] = {}


def _summarizable(rec: Mapping[str, Any]) -> bool:
    """Whether :func:`summarize` can count the record: an error, or an outcome with its metrics."""
    from .episode import OUTCOMES

    if rec.get("outcome") == "error":
        return True
    if rec.get("outcome") not in OUTCOMES or not isinstance(rec.get("metrics"), dict):
        return False
    try:
        _TrialMetrics.model_validate(rec["metrics"])
    except ValidationError:
        return False
    return True


def summarize(plan: SweepPlan, records: Iterable[Mapping[str, Any]]) -> dict[str, Any]:
    """``summary.json``: per point and arm the rates with Wilson intervals and the failed
    trials; per point Fisher's exact test of every arm against the reference, Holm-adjusted
    over the arms of that point (:func:`bayesarb.experiment.compare_statistics`)."""
    from .experiment import TrialResult, compare_statistics

    by_point: dict[int, list[TrialResult]] = {}
    failed: dict[tuple[int, str], int] = {}
    for r in records:
        point, arm = int(r["point"]), str(r["arm"])
        if r["outcome"] == "error":
            failed[(point, arm)] = failed.get((point, arm), 0) + 1
        else:
            summary = {"outcome": r["outcome"], **r.get("metrics", {})}
            by_point.setdefault(point, []).append(TrialResult(arm, int(r["index"]), int(r["seed"]), summary))
    points = []
    for p in plan.points:
        stats = compare_statistics(by_point.get(p.index, []), plan.arms,
                                   moving=plan.scenarios[p.index].moving_obstacle_names(), reference=plan.reference)
        for arm, a in stats["arms"].items():
            a["failed"] = failed.get((p.index, arm), 0)
        points.append({"point": p.index, "values": p.values, "seed": p.seed, "arms": stats["arms"],
                       "tests": stats["pairwise"]})
    n_failed = sum(failed.values())
    return {"format": FORMAT, "sweep": plan.name, "hash": plan.hash, "scenario_file": str(plan.scenario_file),
            "parameters": plan.parameters, "kind": plan.normalised["kind"], "arms": plan.arms,
            "reference": plan.reference, "trials_per_point": plan.spec.trials, "seed": plan.spec.seed,
            "trials_total": plan.total, "failed": n_failed, "points": points}


# -- the results folder ------------------------------------------------------------------------


class SweepFolder:
    """A sweep's results folder, fresh or resumed.

    Fresh (``resume=False``): the folder must be new or empty. Resumed: its ``sweep.json``
    must carry the same hash as the sweep file now (the normalised sweep, the scenario
    document and its model files); otherwise the resume is refused. Reading
    ``trials.jsonl`` ignores a half-written last line (and cuts it off, so the next line
    starts clean), lines that do not parse, and a second record of a trial already seen;
    :meth:`missing` lists the trials that have no record.
    """

    def __init__(self, plan: SweepPlan, out: str | os.PathLike[str], resume: bool = False) -> None:
        self.plan = plan
        self.path = Path(out)
        self.resume = resume
        self.records: dict[tuple[int, str, int], dict[str, Any]] = {}
        self.ignored_lines = 0
        self._fh: Any = None
        self._last_sync = 0.0

    # -- opening
    def check(self) -> None:
        """Refuse a folder this sweep cannot start or resume in (nothing is written)."""
        self._check()

    def _check(self) -> Path:
        path = self.path
        meta = path / "sweep.json"
        if path.exists() and not path.is_dir():
            raise SweepError("--out must be a directory; a file of that name exists", file=path)
        other = results_folder.written_by(path) if path.is_dir() else None
        if other not in (None, "sweep"):  # said as 'not empty' or 'no sweep.json' (with --resume)
            raise SweepError(f"the folder holds the results of 'bayesarb {other}', not a sweep: "
                             f"{'there is nothing to resume' if self.resume else 'a sweep needs a new or empty folder'}"
                             "; choose another folder", file=path)
        if not self.resume:
            if path.is_dir() and any(path.iterdir()):
                hint = ("it holds a sweep: continue it with --resume, or choose another folder"
                        if meta.exists() else "it is not empty; choose a new or empty folder")
                raise SweepError(hint, file=path)
        else:
            if not meta.is_file():
                raise SweepError("nothing to resume: no sweep.json (start the sweep without --resume)", file=path)
            try:
                stored = json.loads(meta.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise SweepError(f"unreadable: {exc}", file=meta) from None
            if not isinstance(stored, dict) or stored.get("format") != FORMAT:
                raise SweepError("not a sweep folder written by this version", file=meta)
            if stored.get("hash") != self.plan.hash:
                raise SweepError(
                    f"the sweep has changed since this folder was started: {self.plan.file} (with its scenario "
                    f"and model files) now hashes to {self.plan.hash[:12]}, the folder was started with "
                    f"{str(stored.get('hash'))[:12]}; refusing to mix results. Start a new folder, or restore "
                    f"the files as they were", file=path)
        return path

    def open(self) -> "SweepFolder":
        path = self._check()
        self._read()  # before the folder is marked incomplete and its summary removed: it may be unreadable
        plots = [p.name for p in path.glob("sweep_*.png")] if path.is_dir() else []
        results_folder.begin(path, "sweep", stale=plots)
        if not self.resume:
            plan = self.plan
            atomic_write_json(path / "sweep.json", {
                "format": FORMAT, "hash": plan.hash, "sweep_file": str(plan.file.resolve()),
                "scenario_file": str(plan.scenario_file), "sweep": plan.normalised, "parameters": plan.parameters,
                "total_trials": plan.total,
                "points": [{"point": p.index, "values": p.values, "seed": p.seed, "trial_seeds": list(p.seeds)}
                           for p in plan.points]})
        try:
            self._fh = open(path / "trials.jsonl", "a", encoding="utf-8")
        except OSError as exc:
            raise SweepError(f"cannot write results: {exc.strerror or exc}", file=path) from None
        return self

    def _read(self) -> None:
        file = self.path / "trials.jsonl"
        if not file.exists():
            return
        regular_file(file, SweepError)  # a FIFO would block, a folder fail after the summary was removed
        try:
            raw = file.read_bytes()
        except OSError as exc:
            raise SweepError(f"cannot read: {exc.strerror or exc}", file=file) from None
        end = raw.rfind(b"\n") + 1
        if end < len(raw):  # a half-written last line (the writer was killed mid-line)
            self.ignored_lines += 1
            with open(file, "r+b") as fh:
                fh.truncate(end)
        expected = {t.key: t.seed for t in self.plan.trials()}
        for line in raw[:end].splitlines():
            try:
                rec = json.loads(line)
                key = (int(rec["point"]), str(rec["arm"]), int(rec["index"]))
                valid = expected.get(key) == int(rec["seed"]) and _summarizable(rec)
            except (ValueError, KeyError, TypeError, AttributeError):
                valid = False
            if not valid or key in self.records:
                self.ignored_lines += 1
                continue
            self.records[key] = rec

    def missing(self) -> list[Trial]:
        return [t for t in self.plan.trials() if t.key not in self.records]

    # -- writing
    def add(self, outcome: TrialOutcome) -> bool:
        """Append a finished trial (flushed at once); False if it was already recorded."""
        key = outcome.trial.key
        if key in self.records:
            return False
        rec = trial_record(self.plan, outcome)
        self._fh.write(json.dumps(rec, separators=(",", ":")) + "\n")
        self._fh.flush()
        now = time.monotonic()
        if now - self._last_sync >= FSYNC_EVERY_S:
            os.fsync(self._fh.fileno())
            self._last_sync = now
        self.records[key] = rec
        return True

    def close(self) -> None:
        if self._fh is not None:
            try:
                self._fh.flush()
                os.fsync(self._fh.fileno())
            finally:
                self._fh.close()
                self._fh = None

    def complete(self) -> bool:
        return len(self.records) == self.plan.total

    def finish(self, cost: Mapping[str, Any]) -> dict[str, Any]:
        """Write ``summary.json`` (every trial is recorded) and mark the folder complete."""
        self.close()
        ordered = [self.records[t.key] for t in self.plan.trials()]
        summary = summarize(self.plan, ordered)
        summary["cost"] = dict(cost)
        atomic_write_json(self.path / "summary.json", summary)
        mark_complete(self.path)
        return summary
