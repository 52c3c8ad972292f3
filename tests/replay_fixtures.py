"""Results folders for the replay tests: a real (short) comparison on the paper scenario
under a hostile name, a run folder, and hand-made traces."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from bayesarb.cli import main

ROOT = Path(__file__).resolve().parent.parent
HOSTILE = "<script>alert(1)</script>"


def short_paper(folder: Path, name: str = HOSTILE, time_limit: float = 6.0) -> Path:
    doc = yaml.safe_load((ROOT / "scenarios" / "paper.yaml").read_text())
    doc["name"] = name
    doc["time_limit"] = time_limit
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "short.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def compare_results(folder: Path, trials: int = 2) -> Path:
    scenario = short_paper(folder)
    out = folder / "res"
    assert main(["compare", str(scenario), "--trials", str(trials), "--jobs", "1", "--no-progress", "--json",
                 "--out", str(out)]) == 0
    return out


def read_rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
