"""Pybullet world: controller-like ticks per second on a paper-like scenario, with the
kinematic world's figure from the same run as the ratio baseline.

The scenario: the 1 m pen, 4 random cylinders, 2 wanderers, the robot at a random start.
One tick = the Khepera kit's sensors read (16 IR rays + 8 light sensors, 5% noise), a
small reactive driver (straight ahead, turn in place when the front IR sees something)
and one world step (control step 0.1 s; pybullet: 10 physics steps of 0.01 s); a new
episode starts after a collision, the goal or the time limit. The same loop runs on both
worlds, in this process, one core. With ``--controller`` it also times the full control
loop (perception, exact engine, behavior network) on ``scenarios/paper.yaml``.

    .venv/bin/python benchmarks/bench_pybullet.py [--ticks N] [--controller] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from bayesarb.interfaces import MotorCommand
from bayesarb.plugins import get_host
from bayesarb.testing.world import arena_scenario

ROOT = Path(__file__).resolve().parents[1]


def paper_like() -> Any:
    return arena_scenario(
        name="paper-like",
        static_obstacles={"count": 4, "radius": 0.03},
        moving_obstacles=[{"count": 2, "motion": "wander", "speed": 0.08}],
        robot={"start": {"x": [0.05, 0.5], "y": [0.05, 0.5]}},
        goal={"x": 0.9, "y": 0.9, "radius": 0.1},
        time_limit=60.0,
    )


def ticks_per_s(world: Any, ticks: int, repeat: int = 3) -> tuple[float, float, int]:
    """Ticks per wall-clock second and per CPU second of this process (the loop is
    single-threaded, so the latter is the one-core figure on a shared machine), each the
    best of ``repeat`` rounds; also the episodes a round ran."""
    host = get_host()
    ir = host.get("sensor", "ir").factory(noise=0.05)
    light = host.get("sensor", "light").factory(noise=0.05)
    best, best_cpu, episodes = math.inf, math.inf, 0
    for r in range(repeat):
        rng = np.random.default_rng(r)
        seed = 100 * r
        world.reset(seed)
        episodes = 1
        t0, c0 = time.perf_counter(), time.process_time()
        for _ in range(ticks):
            front = ir.read(world, rng)[1:5]
            light.read(world, rng)
            cmd = MotorCommand(-0.06, 0.06) if front.max() > 200 else MotorCommand(0.12, 0.12)
            obs, _ = world.step(cmd)
            if obs.done:
                seed += 1
                episodes += 1
                world.reset(seed)
        best = min(best, time.perf_counter() - t0)
        best_cpu = min(best_cpu, time.process_time() - c0)
    return ticks / best, ticks / best_cpu, episodes


def controller_ticks_per_s(world_name: str, episodes: int) -> float:
    from bayesarb.control import Controller
    from bayesarb.scenario import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / "paper.yaml").with_overrides(world=world_name)
    controller = Controller(scenario, arm="proposed")
    try:
        ticks, spent = 0, 0.0
        for seed in range(episodes):
            t0 = time.perf_counter()
            result = controller.run(seed)
            spent += time.perf_counter() - t0
            ticks += result.summary["ticks"]
        return ticks / spent
    finally:
        controller.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=3000)
    ap.add_argument("--controller", action="store_true", help="also time the full control loop on scenarios/paper.yaml")
    ap.add_argument("--episodes", type=int, default=5, help="episodes per world for --controller")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    host = get_host()
    scenario = paper_like()
    bullet = host.get("world", "pybullet").factory(scenario)
    out: dict[str, Any] = {"scenario": "1 m pen, 4 cylinders, 2 wanderers, 16 IR rays + 8 light, reactive driver",
                           "physics_steps_per_tick": bullet.substeps}
    try:
        rate, cpu_rate, episodes = ticks_per_s(bullet, args.ticks)
    finally:
        bullet.close()
    out["pybullet_ticks_per_s"] = round(rate)
    out["pybullet_ticks_per_cpu_s"] = round(cpu_rate)
    out["pybullet_episodes"] = episodes
    if "kinematic" in host.names("world"):
        kinematic = host.get("world", "kinematic").factory(scenario)
        k_rate, k_cpu, _ = ticks_per_s(kinematic, args.ticks)
        kinematic.close()
        out["kinematic_ticks_per_s"] = round(k_rate)
        out["kinematic_ticks_per_cpu_s"] = round(k_cpu)
        out["pybullet_vs_kinematic"] = round(cpu_rate / k_cpu, 3)
    if args.controller:
        for name in ("pybullet", "kinematic"):
            if name in host.names("world"):
                out[f"{name}_controller_ticks_per_s"] = round(controller_ticks_per_s(name, args.episodes))
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:34s} {v}")


if __name__ == "__main__":
    main()
