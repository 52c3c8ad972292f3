"""What ``bayesarb learn`` costs on paper-scenario traces.

    .venv/bin/python benchmarks/bench_learn.py [--episodes 1000] [--data DIR] [--em-ticks 5000]

1. Logs ``--episodes`` episodes of ``scenarios/paper.yaml``'s proposed arm with the
   ground truth (one trace file per episode, written as it finishes, into ``--data``;
   an existing folder with enough traces is reused, so a second run skips this step).
2. **Fully observed**: learns the nodes whose families the traces observe in every row
   (``previous_behavior`` and the four direction nodes: counts only; not
   ``distance_of_obstacles``, whose truth is missing while nothing is in range although
   the perception may still give it evidence) from every trace, timed from reading the files to the written model, against
   the baseline of only reading the files (JSON parsing and checking) in the same run.
3. **EM**: the hidden ``distance0..7`` make ``position_of_obstacles`` and the distance
   nodes an EM problem; times EM iterations on the first ``--em-ticks`` ticks and reports
   seconds per iteration and per 1,000 ticks, against one batched engine query of the
   same rows (the E-step's floor: every iteration needs at least that).

One core (the BLAS limited to one thread, as the command does).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
NETWORK = REPO / "framework" / "bayesarb" / "models" / "paper_bayes.yaml"
OBSERVED = ["previous_behavior", "left_object", "right_object", "front_object", "rear_object"]


def log_episodes(data: Path, episodes: int) -> list[Path]:
    from bayesarb.control import Controller
    from bayesarb.experiment import trial_seeds
    from bayesarb.scenario import load_scenario

    data.mkdir(parents=True, exist_ok=True)
    existing = sorted(data.glob("proposed-*.jsonl"))
    if len(existing) >= episodes:
        return existing[:episodes]
    scenario = load_scenario(REPO / "scenarios" / "paper.yaml")
    controller = Controller(scenario, arm="proposed")
    started = time.perf_counter()
    files, ticks = [], 0
    for i, seed in enumerate(trial_seeds(scenario.seed, episodes)):
        path = data / f"proposed-{seed}.jsonl"
        if not path.exists():
            result = controller.run(seed, trace=True, truth=True)
            ticks += len(result.trace)
            tmp = path.with_suffix(".tmp")
            with open(tmp, "w") as fh:
                for row in result.trace:
                    fh.write(json.dumps(row, separators=(",", ":")) + "\n")
            tmp.rename(path)
        files.append(path)
        if (i + 1) % 100 == 0:
            print(f"  logged {i + 1}/{episodes} episodes ({time.perf_counter() - started:.0f} s)", flush=True)
    controller.close()
    return files


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--data", default=None, help="folder for the traces (default: a temporary one)")
    ap.add_argument("--em-ticks", type=int, default=5000)
    ap.add_argument("--em-iterations", type=int, default=3)
    args = ap.parse_args()

    from threadpoolctl import threadpool_limits

    threadpool_limits(1)
    import numpy as np

    from bayesarb.bayesnet import EvidenceBatch, load_bayesnet
    from bayesarb.learning import Prior, learn
    from bayesarb.tracedata import read_traces
    from bayesarb_exact.engine import ExactEngine

    data = Path(args.data) if args.data else Path(tempfile.mkdtemp(prefix="bench_learn_"))
    print(f"traces in {data}")
    files = log_episodes(data, args.episodes)
    start = load_bayesnet(NETWORK)

    t0, c0 = time.perf_counter(), time.process_time()
    traces = read_traces(start, files)
    t_read, c_read = time.perf_counter() - t0, time.process_time() - c0
    print(f"{len(files)} episodes, {traces.ticks} ticks, {sum(f.stat().st_size for f in files) / 1e6:.0f} MB of traces")

    t0, c0 = time.perf_counter(), time.process_time()
    traces = read_traces(start, files)
    result = learn(start, traces.learning, ExactEngine, learn_nodes=OBSERVED, prior=Prior(10.0))
    out = data / "learned.json"
    out.write_text(json.dumps(result.model.to_dict()))
    t_full, c_full = time.perf_counter() - t0, time.process_time() - c0
    assert not result.em
    print(f"fully observed ({', '.join(OBSERVED)}): {t_full:.1f} s wall, {c_full:.1f} s CPU from the files to "
          f"the model (target <= 60 s); reading alone {t_read:.1f} s wall, {c_read:.1f} s CPU: "
          f"x{c_full / c_read:.2f} of reading (CPU)")
    import os

    print(f"  load average while measuring: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")

    # EM on the first em_ticks ticks
    take, groups = args.em_ticks, []
    for b in traces.learning:
        n = min(b.size, take)
        if n <= 0:
            break
        groups.append(EvidenceBatch({k: v[:n] for k, v in b.hard.items()}, {k: v[:n] for k, v in b.soft.items()}, n))
        take -= n
    n_em = sum(b.size for b in groups)
    engine = ExactEngine(start)
    t0 = time.perf_counter()
    for b in groups:
        engine.posteriors_batch(b)
    t_query = time.perf_counter() - t0
    seconds = []
    learn(start, groups, ExactEngine, prior=Prior(10.0), max_iterations=args.em_iterations, tolerance=0.0,
          on_iteration=lambda it: seconds.append(it.seconds))
    per = float(np.median(seconds))
    print(f"EM, all 18 nodes ({n_em} ticks): {per:.2f} s per iteration (median of {len(seconds)}), "
          f"{1000 * per / n_em:.3f} s per 1,000 ticks; one batched query of the same rows {t_query:.3f} s: "
          f"x{per / t_query:.0f} of it")
    print(f"  at that rate {traces.ticks} ticks would take about {per * traces.ticks / n_em:.0f} s per iteration")


if __name__ == "__main__":
    main()
