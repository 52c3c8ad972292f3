"""How often the exact engine and pomegranate (loopy belief propagation) lead the robot to
the same behavior on the paper scenario.

Two measures:

* open loop — the proposed arm runs with the exact engine; every tick's evidence is
  answered by both engines; β follows from each engine's posteriors, and the behavior
  network is replayed along the same propositions with each β. Reported: the share of
  ticks where β points at the same module, and where the replayed selection is the same
  (the exact replay must reproduce the recorded run: a built-in check);
* closed loop — whole episodes with each engine on the same seeds: the share of trials
  with the same outcome, and both success rates.

Usage::

    .venv/bin/python benchmarks/engine_agreement.py [--trials 20] [--seed 2005]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from bayesarb.bayesnet import Evidence, compute_bias
from bayesarb.control import Controller
from bayesarb.experiment import trial_seeds
from bayesarb.plugins import get_host
from bayesarb.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default=str(ROOT / "scenarios" / "paper.yaml"))
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=None)
    args = ap.parse_args()

    scenario = load_scenario(args.scenario)
    seed = scenario.seed if args.seed is None else args.seed
    seeds = trial_seeds(seed, args.trials)
    host = get_host()
    exact_ctrl = Controller(scenario, arm="proposed")
    model = exact_ctrl.model
    assert model is not None
    pom = host.get("engine", "pomegranate").factory(model)
    exact = exact_ctrl.engine
    modules = exact_ctrl.module_names
    xi = exact_ctrl.xi

    ticks = same_beta = same_selected = replay_ok = 0
    max_diff = 0.0
    t_pom = 0.0
    for s in seeds:
        result = exact_ctrl.run(s, trace=True)
        rows = [Evidence(hard={k: v for k, v in r["evidence"]["hard"].items() if k in model},
                         soft={k: v for k, v in r["evidence"]["soft"].items() if k in model})
                for r in result.trace]
        batch = model.batch(rows)
        post_exact = exact.posteriors_batch(batch)
        t0 = time.perf_counter()
        post_pom = pom.posteriors_batch(batch)
        t_pom += time.perf_counter() - t0
        for name in model.node_names:
            max_diff = max(max_diff, float(np.max(np.abs(post_exact[name] - post_pom[name]))))
        nets = {}
        for label in ("exact", "pomegranate"):
            net = host.get("dynamics", scenario.controller.dynamics).factory(exact_ctrl.spec)
            net.reset()
            nets[label] = net
        for i, row in enumerate(result.trace):
            b_exact, _ = compute_bias(model, {k: v[i] for k, v in post_exact.items()}, xi, modules)
            b_pom, _ = compute_bias(model, {k: v[i] for k, v in post_pom.items()}, xi, modules)
            r_exact = nets["exact"].step(row["propositions"], b_exact)
            r_pom = nets["pomegranate"].step(row["propositions"], b_pom)
            ticks += 1
            same_beta += b_exact == b_pom
            same_selected += r_exact.selected == r_pom.selected
            replay_ok += r_exact.selected == row["selected"]
    print(f"scenario {scenario.name}, {len(seeds)} trials from seed {seed}, proposed arm, {ticks} ticks")
    print(f"open loop: max |P_exact - P_pomegranate| over all nodes and ticks = {max_diff:.2e}")
    print(f"open loop: same beta on {same_beta}/{ticks} ticks ({same_beta / ticks:.1%}); "
          f"same selection on {same_selected}/{ticks} ({same_selected / ticks:.1%})")
    print(f"check: exact replay reproduces the recorded selection on {replay_ok}/{ticks} ticks")
    print(f"pomegranate batch time: {t_pom:.2f} s for {ticks} rows")

    pom_scenario = scenario.with_overrides(**{"controller.engine": "pomegranate"})
    pom_ctrl = Controller(pom_scenario, arm="proposed")
    same_outcome = succ_exact = succ_pom = 0
    t0 = time.perf_counter()
    for s in seeds:
        a = exact_ctrl.run(s).summary
        b = pom_ctrl.run(s).summary
        same_outcome += a["outcome"] == b["outcome"]
        succ_exact += a["outcome"] == "success"
        succ_pom += b["outcome"] == "success"
    print(f"closed loop: same outcome in {same_outcome}/{len(seeds)} trials; success exact {succ_exact}/{len(seeds)}, "
          f"pomegranate {succ_pom}/{len(seeds)} ({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
