"""PNG figures from a ``bayesarb sweep --out`` folder.

``sweep_<parameter>.png``  success rate with 95% Wilson intervals against each swept
                           parameter, one line per arm. With several parameters the
                           trials of every point sharing a value are pooled (the rate
                           over the other parameters' values).
``sweep_<p>__<q>.png``     a heat map of the success rate over two grid parameters,
                           one panel per arm (pooled over any further parameters).

Random-sample sweeps get the curves (one point per sample, in order of the value) but
no heat map: their values do not form a grid.
"""

from __future__ import annotations

import itertools
import json
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, TypeGuard

from .errors import InputError
from .fileio import read_text

__all__ = ["plot_sweep", "pooled_rates"]

#: heat maps drawn at most (pairs of parameters)
MAX_HEATMAPS = 6


def _slug(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_")


def _key(v: Any) -> str:
    return json.dumps(v, sort_keys=True)


def _whole(c: object) -> TypeGuard[int]:
    """A count: a whole number >= 0 (not a bool)."""
    return isinstance(c, int) and not isinstance(c, bool) and c >= 0


def pooled_rates(summary: Mapping[str, Any], params: Sequence[str]) -> dict[str, dict[tuple[str, ...], tuple[int, int]]]:
    """Per arm: (successes, trials) pooled over every point sharing the values of ``params``."""
    out: dict[str, dict[tuple[str, ...], tuple[int, int]]] = {arm: {} for arm in summary["arms"]}
    for point in summary["points"]:
        key = tuple(_key(point["values"][p]) for p in params)
        for arm in summary["arms"]:
            a = point["arms"][arm]
            k, n = out[arm].get(key, (0, 0))
            out[arm][key] = (k + int(a["successes"]), n + int(a["trials"]))
    return out


def _load(folder: Path) -> dict[str, Any]:
    """``summary.json`` of a sweep folder, checked for what the figures read: the arms
    and parameters (lists of names) and, per point, its values and every arm's
    successes out of its trials."""
    file = folder / "summary.json"
    try:
        summary = json.loads(read_text(file))
    except ValueError as exc:
        raise InputError(f"unreadable: {exc}", file=file) from None
    if not isinstance(summary, dict):
        raise InputError(f"must be a JSON object, got {type(summary).__name__}: not a sweep summary", file=file)
    for key in ("arms", "parameters", "points"):
        if key not in summary:
            raise InputError("missing: not a sweep summary", file=file, key_path=key)
    for key in ("arms", "parameters"):
        if not isinstance(summary[key], list) or not summary[key] or not all(isinstance(v, str) for v in summary[key]):
            raise InputError(f"must be a non-empty list of names, got {summary[key]!r}", file=file, key_path=key)
    if not isinstance(summary["points"], list) or not summary["points"]:
        raise InputError("must be a non-empty list of points", file=file, key_path="points")
    for i, point in enumerate(summary["points"]):
        values = point.get("values") if isinstance(point, dict) else None
        if not isinstance(values, dict) or any(p not in values for p in summary["parameters"]):
            raise InputError(f"must map every parameter ({', '.join(summary['parameters'])}) to its value",
                             file=file, key_path=["points", i, "values"])
        for arm in summary["arms"]:
            a = point["arms"].get(arm) if isinstance(point.get("arms"), dict) else None
            counts = [a.get(k) for k in ("successes", "trials")] if isinstance(a, dict) else [None, None]
            successes, trials = counts
            if not (_whole(successes) and _whole(trials)) or successes > trials:
                got = f"successes {counts[0]!r}, trials {counts[1]!r}" if isinstance(a, dict) else repr(a)
                raise InputError(f"must hold the arm's successes out of its trials (whole numbers, successes "
                                 f"<= trials), got {got}", file=file, key_path=["points", i, "arms", arm])
    return summary


def _sortable(values: list[Any]) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def plot_sweep(folder: str | Path, out: str | Path | None = None) -> tuple[list[Path], list[str]]:
    """Draw every figure of a sweep folder into ``out`` (default: the folder)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .experiment import wilson_interval

    folder = Path(folder)
    target = Path(out) if out is not None else folder
    target.mkdir(parents=True, exist_ok=True)
    summary = _load(folder)
    arms: list[str] = list(summary["arms"])
    params: list[str] = list(summary["parameters"])
    written: list[Path] = []
    notes: list[str] = []

    def save(fig: Any, name: str) -> None:
        FigureCanvasAgg(fig)
        path = target / name
        fig.savefig(path, dpi=120)
        written.append(path)

    for param in params:
        pooled = pooled_rates(summary, [param])
        raw = {k: json.loads(k[0]) for k in pooled[arms[0]]}
        keys = list(raw)
        numeric = _sortable(list(raw.values()))
        if numeric:
            keys.sort(key=lambda k: raw[k])
        fig = Figure(figsize=(6.0, 4.0))
        ax = fig.add_subplot(1, 1, 1)
        xs = [raw[k] for k in keys] if numeric else list(range(len(keys)))
        for j, arm in enumerate(arms):
            rates, lo, hi = [], [], []
            for k in keys:
                s, n = pooled[arm][k]
                low, high = wilson_interval(s, n)
                r = s / n if n else float("nan")
                rates.append(r)
                lo.append(r - low)
                hi.append(high - r)
            # arms side by side a little, so their intervals do not hide each other
            step = (max(xs) - min(xs)) / max(1, len(xs) - 1) if numeric and len(xs) > 1 else 1.0
            shift = (j - (len(arms) - 1) / 2) * 0.04 * step
            ax.errorbar([x + shift for x in xs], rates, yerr=[lo, hi], marker="o", capsize=3, label=arm)
        if not numeric:
            ax.set_xticks(xs)
            ax.set_xticklabels([json.dumps(raw[k]) for k in keys], rotation=30, ha="right")
        ax.set_xlabel(param)
        ax.set_ylabel("success rate (95% Wilson interval)")
        ax.set_ylim(-0.02, 1.02)
        pooled_over = [p for p in params if p != param]
        title = summary.get("sweep", "sweep") + (f" (pooled over {', '.join(pooled_over)})" if pooled_over else "")
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        save(fig, f"sweep_{_slug(param)}.png")

    if summary.get("kind") == "random" and len(params) >= 2:
        notes.append("no heat map: random samples do not form a grid")
    elif len(params) >= 2:
        pairs = list(itertools.combinations(params, 2))
        if len(pairs) > MAX_HEATMAPS:
            notes.append(f"heat maps for the first {MAX_HEATMAPS} of {len(pairs)} parameter pairs")
        for p, q in pairs[:MAX_HEATMAPS]:
            pooled = pooled_rates(summary, [p, q])
            pv = sorted({k[0] for k in pooled[arms[0]]}, key=lambda k: json.loads(k) if _sortable([json.loads(k)]) else k)
            qv = sorted({k[1] for k in pooled[arms[0]]}, key=lambda k: json.loads(k) if _sortable([json.loads(k)]) else k)
            fig = Figure(figsize=(4.2 * len(arms) + 1.0, 3.8))
            image = None
            for j, arm in enumerate(arms):
                ax = fig.add_subplot(1, len(arms), j + 1)
                grid = [[float("nan")] * len(pv) for _ in qv]
                for (a, b), (s, n) in pooled[arm].items():
                    grid[qv.index(b)][pv.index(a)] = s / n if n else float("nan")
                image = ax.imshow(grid, origin="lower", vmin=0.0, vmax=1.0, cmap="viridis", aspect="auto")
                for yi, row in enumerate(grid):
                    for xi, v in enumerate(row):
                        if v == v:
                            ax.text(xi, yi, f"{100 * v:.0f}%", ha="center", va="center", fontsize=7,
                                    color="white" if v < 0.6 else "black")
                ax.set_xticks(range(len(pv)))
                ax.set_xticklabels([_short(json.loads(v)) for v in pv], fontsize=7)
                ax.set_yticks(range(len(qv)))
                ax.set_yticklabels([_short(json.loads(v)) for v in qv], fontsize=7)
                ax.set_xlabel(p, fontsize=8)
                ax.set_ylabel(q, fontsize=8)
                ax.set_title(f"{arm}: success rate", fontsize=9)
            if image is not None:
                fig.colorbar(image, ax=fig.axes, shrink=0.8)
            save(fig, f"sweep_{_slug(p)}__{_slug(q)}.png")
    return written, notes


def _short(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float) else json.dumps(v)
