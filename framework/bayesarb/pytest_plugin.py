"""pytest plugin: scenario files with an ``expect:`` block become test items.

Installed with bayesarb (the ``pytest11`` entry point ``bayesarb``), so any project can
keep scenario files as a regression suite. Configure where they live::

    # pyproject.toml
    [tool.pytest.ini_options]
    bayesarb_scenarios = ["scenarios/regression"]      # folders, files or globs

or on the command line: ``pytest --bayesarb-scenarios scenarios/mine``. Only YAML files
under those paths that have a top-level ``expect:`` key are collected; a file there that
does not load (broken YAML, a schema error) is collected as a failing item carrying the
loader's message. When pytest runs its ``testpaths`` (no paths given on the command
line), the scenario paths are collected as well, so a bare ``pytest`` runs them.

Items (see :func:`bayesarb.expect.plan_batches`): one per seed for single-run
expectations, one per batch of seeded trials for rate expectations. A failing item
reports what was expected, what happened, the seed(s), and where the traces of the
failing runs were written (pytest's temporary directory, or ``.bayesarb-results/``
when the ``tmpdir`` plugin is disabled) -- not a traceback.
"""

from __future__ import annotations

import glob
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

__all__ = [
    "pytest_addoption",
    "pytest_configure",
    "pytest_collect_file",
    "ScenarioFile",
    "ScenarioItem",
    "ScenarioLoadItem",
    "ScenarioCheckFailed",
]

_INI = "bayesarb_scenarios"
_EXPECT_LINE = re.compile(rb"^expect\s*:", re.MULTILINE)
#: traces of at most this many failing runs are written per item
MAX_TRACES = 5
_ROOTS_KEY = pytest.StashKey[list]()


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addini(_INI, "scenario files or folders (globs allowed) collected as tests",
                  type="linelist", default=[])
    group = parser.getgroup("bayesarb", "bayesarb scenario regression suites")
    group.addoption("--bayesarb-scenarios", action="append", default=[], metavar="PATH",
                    help="scenario files or folders (globs allowed) collected as tests; "
                         f"replaces the '{_INI}' ini option")


def _base_dir(config: pytest.Config) -> Path:
    inipath = getattr(config, "inipath", None)
    return Path(inipath).parent if inipath else Path(config.rootpath)


def _configured_roots(config: pytest.Config) -> list[Path]:
    """The scenario paths, globs expanded; CLI paths are relative to the invocation
    directory, ini paths to the configuration file."""
    cli = config.getoption("--bayesarb-scenarios") or []
    if cli:
        base, patterns = Path(config.invocation_params.dir), list(cli)
    else:
        base, patterns = _base_dir(config), list(config.getini(_INI) or [])
    roots: list[Path] = []
    for pattern in patterns:
        full = pattern if os.path.isabs(pattern) else str(base / pattern)
        matches = glob.glob(full, recursive=True) if glob.has_magic(full) else [full]
        roots.extend(Path(m).resolve() for m in matches if os.path.exists(m))
    return roots


def _under(path: Path, roots: list[Path]) -> bool:
    return any(path == r or r in path.parents for r in roots)


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "bayesarb_scenario: a test item built from a scenario file's expect: block")
    roots = _configured_roots(config)
    config.stash[_ROOTS_KEY] = roots
    # A bare `pytest` collects `testpaths` only; add the scenario paths so they run too.
    # With explicit paths on the command line only --bayesarb-scenarios paths are added.
    source = getattr(config, "args_source", None)
    add_all = source is not None and source == pytest.Config.ArgsSource.TESTPATHS
    extra = roots if (add_all or config.getoption("--bayesarb-scenarios")) else []
    if not extra or source == pytest.Config.ArgsSource.INVOCATION_DIR:
        return
    current = [Path(str(a).split("::")[0]).resolve() for a in config.args]
    for root in extra:
        if not _under(root, current):
            config.args.append(str(root))
            current.append(root)


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> "ScenarioFile | None":
    if file_path.suffix not in (".yaml", ".yml"):
        return None
    roots = parent.config.stash.get(_ROOTS_KEY, [])
    if not roots or not _under(file_path.resolve(), roots):
        return None
    try:
        raw = file_path.read_bytes()
    except OSError:
        return None
    if not _EXPECT_LINE.search(raw):
        return None
    return ScenarioFile.from_parent(parent, path=file_path)


class ScenarioCheckFailed(Exception):
    """Raised by an item whose runs did not meet the expectations (reported without a traceback)."""

    def __init__(self, lines: list[str]) -> None:
        self.lines = lines
        super().__init__("\n".join(lines))


class ScenarioFile(pytest.File):
    """A scenario file with an ``expect:`` block: its items are seed batches."""

    def collect(self) -> Iterator[pytest.Item]:
        from .errors import BayesarbError
        from .expect import plan_batches
        from .scenario import load_scenario

        try:
            scenario = load_scenario(self.path)
        except BayesarbError as exc:
            yield ScenarioLoadItem.from_parent(self, name="load", message=str(exc))
            return
        try:
            batches = plan_batches(scenario)
        except ValueError as exc:
            yield ScenarioLoadItem.from_parent(self, name="expect", message=f"{self.path}: expect: {exc}")
            return
        for batch in batches:
            yield ScenarioItem.from_parent(self, name=f"{scenario.name}[{batch.label}]", scenario=scenario,
                                           batch=batch)

    def controller(self, scenario: Any, arm: str) -> Any:
        """One controller per arm, shared by this file's items and closed at teardown."""
        cache = self.__dict__.setdefault("_controllers", {})
        if arm not in cache:
            from .arms import build_arm

            cache[arm] = build_arm(scenario, arm)
        return cache[arm]

    def teardown(self) -> None:
        for controller in self.__dict__.pop("_controllers", {}).values():
            controller.close()


class ScenarioLoadItem(pytest.Item):
    """A scenario file under the configured paths that does not load: a failing item."""

    def __init__(self, *, message: str, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.message = message

    def runtest(self) -> None:
        raise ScenarioCheckFailed([f"invalid scenario file: {self.message}"])

    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> str:
        if isinstance(excinfo.value, ScenarioCheckFailed):
            return "\n".join(excinfo.value.lines)
        return str(super().repr_failure(excinfo))

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.path, None, f"scenario file {self.path.name}"


class ScenarioItem(pytest.Item):
    """One seed (single-run expectations) or one batch of seeded trials."""

    def __init__(self, *, scenario: Any, batch: Any, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.scenario = scenario
        self.batch = batch
        self.add_marker("bayesarb_scenario")

    # -- running -----------------------------------------------------------------
    def _controller(self, arm: str) -> Any:
        parent = self.parent
        if isinstance(parent, ScenarioFile):
            return parent.controller(self.scenario, arm)
        from .arms import build_arm  # pragma: no cover - items always live in a ScenarioFile

        return build_arm(self.scenario, arm)

    def runtest(self) -> None:
        from .expect import single_run_failures, trial_failures

        summaries: dict[str, list[dict[str, Any]]] = {arm: [] for arm in self.batch.arms}
        if self.batch.base_seed is not None:
            from .experiment import run_trials

            results = run_trials(self.scenario, arms=self.batch.arms, trials=len(self.batch.seeds),
                                 seed=self.batch.base_seed, jobs=1,
                                 controller_factory=lambda _scenario, arm: self._controller(arm))
            for r in results:
                summaries[r.arm].append(r.summary)
        else:
            for arm in self.batch.arms:
                controller = self._controller(arm)
                summaries[arm] = [controller.run(seed).summary for seed in self.batch.seeds]
        expect = self.scenario.expect
        if self.batch.kind == "single":
            summary = summaries[expect.arm][0]
            failures = single_run_failures(self.scenario, summary)
            bad = [(expect.arm, summary["seed"])] if failures else []
        else:
            failures = trial_failures(expect, summaries)
            bad = [(arm, s["seed"]) for arm in self.batch.arms for s in summaries[arm]
                   if s["outcome"] != "success"] if failures else []
            if failures and not bad:  # e.g. a behavior that should not run: keep every trace
                bad = [(expect.arm, seed) for seed in self.batch.seeds]
        if not failures:
            return
        written = [self._write_trace(arm, seed) for arm, seed in bad[:MAX_TRACES]]
        raise ScenarioCheckFailed(self._report(failures, summaries, written, len(bad)))

    def _results_dir(self) -> Path:
        factory = getattr(self.config, "_tmp_path_factory", None)  # set by pytest's tmpdir plugin
        if factory is not None:
            base = Path(factory.getbasetemp()) / "bayesarb"
        else:
            base = Path(self.config.rootpath) / ".bayesarb-results"
        safe = re.sub(r"[^A-Za-z0-9_.=,+-]+", "_", self.name)
        return base / self.path.stem / safe

    def _write_trace(self, arm: str, seed: int) -> Path:
        from .fileio import atomic_write_json, atomic_write_jsonl

        # episodes are deterministic per seed: re-run the failing ones with the trace on
        result = self._controller(arm).run(seed, trace=True)
        out = self._results_dir() / f"{arm}-seed{seed}"
        atomic_write_jsonl(out / "trace.jsonl", result.trace)
        atomic_write_json(out / "summary.json", result.summary)
        return out

    def _report(self, failures: list[str], summaries: dict[str, list[dict[str, Any]]], written: list[Path],
                n_bad: int) -> list[str]:
        e = self.scenario.expect
        expected = {k: v for k, v in e.model_dump(exclude_defaults=True).items()}
        lines = [f"scenario {self.scenario.name!r} ({self.path}) did not meet its expectations",
                 f"  expected: {', '.join(f'{k}={v}' for k, v in expected.items()) or '(nothing)'}"]
        if self.batch.kind == "single":
            s = summaries[e.arm][0]
            hit = f" (hit {s['collided_with']})" if s.get("collided_with") else ""
            lines.append(f"  seed {s['seed']}, {e.arm} arm: {s['outcome']}{hit} after {s['time_s']:.1f} s; "
                         f"behaviors {s.get('behaviors', {})}")
        else:
            for arm, runs in summaries.items():
                counts: dict[str, int] = {}
                for s in runs:
                    counts[s["outcome"]] = counts.get(s["outcome"], 0) + 1
                lines.append(f"  {arm} arm over {self._seed_text()}: "
                             + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())))
        lines += [f"  failed: {f}" for f in failures]
        for path in written:
            lines.append(f"  trace: {path / 'trace.jsonl'}")
        if n_bad > len(written):
            lines.append(f"  ({n_bad - len(written)} more failing runs not traced)")
        return lines

    # -- reporting ---------------------------------------------------------------
    def repr_failure(self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None) -> str:
        from .errors import BayesarbError

        if isinstance(excinfo.value, ScenarioCheckFailed):
            return "\n".join(excinfo.value.lines)
        if isinstance(excinfo.value, BayesarbError):  # bad input met while running: the message is enough
            details = getattr(excinfo.value, "details", "")  # a plugin bug inside a trial keeps its traceback
            return f"scenario {self.scenario.name!r} could not run: {excinfo.value}" + (f"\n{details}" if details else "")
        return str(super().repr_failure(excinfo))

    def _seed_text(self) -> str:
        seeds = list(self.batch.seeds)
        if self.batch.kind == "single":
            return f"seed {seeds[0]}"
        if self.batch.base_seed is not None:
            return f"{len(seeds)} trials from base seed {self.batch.base_seed}"
        return f"seeds {', '.join(map(str, seeds))}"

    def reportinfo(self) -> tuple[Path, int | None, str]:
        return self.path, None, f"scenario {self.scenario.name} ({'+'.join(self.batch.arms)} arm, {self._seed_text()})"
