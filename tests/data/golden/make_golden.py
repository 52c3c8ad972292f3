"""Regenerate ``tests/data/golden_paper.json`` (run from the repository root):

    .venv/bin/python tests/data/golden/make_golden.py

The golden file pins the controller's results on a frozen copy of the paper scenario
(``tests/data/golden/paper.yaml`` and its ``models/``), so that performance work on the
world, the kit, the behavior network or the control loop can be checked to change
nothing. Regenerate it only for a deliberate change of results, and say so in the commit.
"""

from __future__ import annotations

import json
from pathlib import Path

from bayesarb.control import Controller
from bayesarb.experiment import trial_seeds
from bayesarb.scenario import load_scenario

HERE = Path(__file__).resolve().parent
OUT = HERE.parent / "golden_paper.json"
#: indices into trial_seeds(2005, 20): successes, a timeout, collisions in both arms
SEED_INDICES = (0, 2, 6, 13, 19)
TRACE_INDEX = 19  # a short episode (a collision in both arms) whose trace is kept
TRACE_KEYS = ("tick", "pose", "obstacles", "readings", "propositions", "posteriors", "bias", "selected",
              "running", "command", "events")


def main() -> None:
    scenario = load_scenario(HERE / "paper.yaml")
    seeds = trial_seeds(2005, 20)
    doc: dict = {"scenario": "tests/data/golden/paper.yaml", "seeds": [seeds[i] for i in SEED_INDICES],
                 "trace_seed": seeds[TRACE_INDEX], "summaries": {}, "traces": {}}
    for arm in ("baseline", "proposed"):
        controller = Controller(scenario, arm)
        doc["summaries"][arm] = [controller.run(s).summary for s in doc["seeds"]]
        rows = controller.run(doc["trace_seed"], trace=True).trace
        doc["traces"][arm] = [{k: row[k] for k in TRACE_KEYS} for row in rows]
        controller.close()
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
