"""Kinematic world and Khepera sensors: steps/s and sensor reads/s on a paper-like scenario.

The scenario: the 1 m pen, 4 random cylinders, 2 wanderers, the robot at a random start,
driven by a small reactive controller (straight ahead, turn in place when the IR sees
something) so the broad phase and the contact path both get exercised; a new episode
starts after a collision or the goal. A sensor read is the 16 IR rays plus the 8 light
sensors. The naive baseline casts the same 16 rays one at a time in a Python loop over
every segment and disc, measured in the same run.

    .venv/bin/python benchmarks/bench_world.py [--steps N] [--json]
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from bayesarb.interfaces import MotorCommand
from bayesarb.plugins import get_host
from bayesarb.testing.world import arena_scenario
from bayesarb_khepera.sensors import IR_RANGE, ir_response


def paper_like():
    return arena_scenario(
        name="paper-like",
        static_obstacles={"count": 4, "radius": 0.03},
        moving_obstacles=[{"count": 2, "motion": "wander", "speed": 0.08}],
        robot={"start": {"x": [0.05, 0.5], "y": [0.05, 0.5]}},
        goal={"x": 0.9, "y": 0.9, "radius": 0.1},
        time_limit=60.0,
    )


def naive_rays(world, origins, angles, max_range):
    """One ray at a time, one body at a time, in plain Python (the baseline)."""
    out = []
    segs = list(zip(world._seg_a.tolist(), world._seg_b.tolist()))
    discs = [(c.x, c.y, c.radius) for c in world.layout.cylinders]
    for name in world.body_names[1:]:
        p = world.body_pose(name)
        discs.append((p.x, p.y, world.body_radius(name)))
    for (ox, oy), a in zip(origins.tolist(), angles.tolist()):
        ux, uy = math.cos(a), math.sin(a)
        best = math.inf
        for (ax, ay), (bx, by) in segs:
            ex, ey = bx - ax, by - ay
            den = ux * ey - uy * ex
            if abs(den) < 1e-12:
                continue
            wx, wy = ax - ox, ay - oy
            s = (wx * ey - wy * ex) / den
            t = (wx * uy - wy * ux) / den
            if s >= 0 and 0 <= t <= 1:
                best = min(best, s)
        for cx, cy, r in discs:
            qx, qy = ox - cx, oy - cy
            b = qx * ux + qy * uy
            c = qx * qx + qy * qy - r * r
            if c <= 0:
                best = 0.0
                continue
            disc = b * b - c
            if disc >= 0:
                s = -b - math.sqrt(disc)
                if s >= 0:
                    best = min(best, s)
        out.append(best if best <= max_range else math.inf)
    return np.array(out)


def rate(fn, n, repeat=5):
    """Calls per second: the best of ``repeat`` rounds of ``n // repeat`` calls (the
    machine may be shared; the best round is the least disturbed)."""
    per = max(1, n // repeat)
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(per):
            fn()
        best = min(best, time.perf_counter() - t0)
    return per / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    host = get_host()
    scenario = paper_like()
    world = host.get("world", "kinematic").factory(scenario)
    ir = host.get("sensor", "ir").factory(noise=0.05)
    light = host.get("sensor", "light").factory(noise=0.05)
    rng = np.random.default_rng(0)
    seed = [0]
    world.reset(0)

    def reactive_step():
        reading = ir.noiseless(world)
        cmd = MotorCommand(-0.06, 0.06) if reading[1:5].max() > 200 else MotorCommand(0.12, 0.12)
        return cmd

    # pre-record commands so the step timing is the world alone
    cmds = []
    for _ in range(args.steps):
        cmd = reactive_step()
        cmds.append(cmd)
        obs, events = world.step(cmd)
        if obs.done:
            seed[0] += 1
            world.reset(seed[0])
    world.reset(0)
    seed[0] = 0
    it = iter(cmds)
    episodes = [1]

    def step():
        obs, _ = world.step(next(it))
        if obs.done:
            seed[0] += 1
            episodes[0] += 1
            world.reset(seed[0])

    steps_per_s = rate(step, args.steps, repeat=1)
    world.reset(3)

    def read():
        ir.read(world, rng)
        light.read(world, rng)

    reads_per_s = rate(read, 2000)
    # the ray comparison at a pose with bodies in reach: a corner and a cylinder beside it
    c0 = world.layout.cylinders[0]
    world.set_robot_pose(c0.x - c0.radius - 0.045, c0.y, 0.4)
    origins, angles = ir.rays_of(world)
    vec = world.ray_distances(origins, angles, IR_RANGE)
    slow = naive_rays(world, origins, angles, IR_RANGE)
    assert np.allclose(np.nan_to_num(vec, posinf=9), np.nan_to_num(slow, posinf=9)), (vec, slow)
    assert np.isfinite(vec).any()
    rays_vec = rate(lambda: world.ray_distances(origins, angles, IR_RANGE), 3000)
    rays_naive = rate(lambda: naive_rays(world, origins, angles, IR_RANGE), 1000)
    world.reset(3)

    def naive_read():
        origins, angles = ir.rays_of(world)
        ir_response(naive_rays(world, origins, angles, IR_RANGE).reshape(8, ir.rays).min(axis=1))
        light.read(world, rng)

    naive_reads = rate(naive_read, 1000)
    out = {
        "scenario": "1 m pen, 4 cylinders, 2 wanderers, reactive driver",
        "world_steps_per_s": round(steps_per_s),
        "episodes": episodes[0],
        "sensor_reads_per_s": round(reads_per_s),
        "sensor_reads_per_s_naive_rays": round(naive_reads),
        "read_ratio_vs_naive": round(reads_per_s / naive_reads, 2),
        "ray_casts_16_per_s": round(rays_vec),
        "ray_casts_16_per_s_naive": round(rays_naive),
        "ray_ratio_vs_naive": round(rays_vec / rays_naive, 2),
    }
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:32s} {v}")


if __name__ == "__main__":
    main()
