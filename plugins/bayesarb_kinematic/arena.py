"""The scenario's rules that every world simulating it shares: the goal light, the
obstacles' motions (built, bound, asked for their commands with their rays in one query,
told of bumps) and wheel-speed limits. When an episode ends (goal, collision, time-out)
is not a world's matter: the control loop's rules decide (:mod:`bayesarb.episode`); a
world reports contacts.

The kinematic world is the reference model of a scenario's arena; the pybullet world
simulates the same arena with Bullet's bodies and is checked against it. What is not a
matter of the simulator — how the lamp lights the floor, how an
obstacle's motion is set up — lives here, once, and both worlds import it. (It lives in
the kinematic plugin because that plugin defines the model and needs numpy only; the
core under ``framework/`` never imports it.)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

# s: within this of the time limit a clock of summed control steps has reached it (the
# control loop's episode rules; re-exported for the worlds' own clocks)
from bayesarb.episode import TIME_TOLERANCE
from bayesarb.interfaces import (BindableMotion, CollisionAwareMotion, Motion, MotorCommand, Pose,
                                 RaySensingMotion, World)
from bayesarb.scenario import Layout, Scenario

__all__ = [
    "TIME_TOLERANCE",
    "light_intensity",
    "clip_wheel",
    "resolve_motions",
    "build_motions",
    "notify_bump",
    "obstacle_commands",
    "ray_sensing",
]

#: m: the facing term divides by the distance to the lamp's foot; below this (the sensor
#: on the goal's centre, deep inside the lit area where facing has no weight) it divides
#: by this instead of by zero
_MIN_DISTANCE = 1e-12


def light_intensity(goal: Any, points: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Light in ``[0, 1]`` at ``points (n, 2)`` for sensors facing ``angles (n,)``, no occlusion.

    1.0 inside the lit area (``goal.radius``); outside it an inverse-square falloff of the
    3D distance to a lamp ``goal.light_height`` above the goal, continuous at the edge
    (``(R^2 + h^2) / (d^2 + h^2)``), times a cardioid ``(1 + cos phi) / 2`` for the
    sensor's facing, blended in over one lit-area radius outside the edge so that the
    field stays continuous. (Python floats, point by point: a light sensor reads eight.)
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2).tolist()
    ang = np.asarray(angles, dtype=float).reshape(-1).tolist()
    gx, gy, lit_radius, strength = goal.x, goal.y, goal.radius, goal.intensity
    h2 = goal.light_height * goal.light_height
    edge = lit_radius * lit_radius + h2  # (R^2 + h^2): the falloff is 1 at the lit area's edge
    sqrt, cos, sin = math.sqrt, math.cos, math.sin
    out = []
    for (px, py), a in zip(pts, ang):
        dx, dy = gx - px, gy - py
        d2 = dx * dx + dy * dy
        d = sqrt(d2)
        falloff = min(1.0, edge / (d2 + h2))  # >= 1 exactly inside the lit area
        facing = 0.5 + 0.5 * (cos(a) * dx + sin(a) * dy) / max(d, _MIN_DISTANCE)
        blend = min(max((d - lit_radius) / lit_radius, 0.0), 1.0)  # 0 at the edge, 1 a radius out
        out.append(min(max(strength * falloff * (1.0 - blend * (1.0 - facing)), 0.0), 1.0))
    return np.array(out)


def clip_wheel(value: float, cap: float) -> float:
    """A commanded wheel speed limited to ``[-cap, cap]``; NaN (a broken behavior) is 0."""
    value = float(value)
    if value != value:
        return 0.0
    return -cap if value < -cap else (cap if value > cap else value)


def resolve_motions(scenario: Scenario, host: Any = None) -> list[Any]:
    """The registered motion item of every ``moving_obstacles`` entry, resolved when the
    world is built so that a typo fails then, with its key path, not mid-run: on ``host``,
    the plugin host the world was built with (the process's default host without one)."""
    if host is None:
        from bayesarb.plugins import get_host

        host = get_host()
    return [host.get("motion", spec.motion, key_path=f"moving_obstacles[{i}].motion", file=scenario.source)
            for i, spec in enumerate(scenario.moving_obstacles)]


def build_motions(scenario: Scenario, items: Sequence[Any], layout: Layout, seed: int,
                  wheel_distance: float, dt: float) -> list[Motion]:
    """One motion per moving obstacle of ``layout``: built from its entry's item with its
    speed and parameters, bound to its body when it is a :class:`BindableMotion`, and
    reset with its own generator (``SeedSequence([seed, 2, k])`` for the k-th obstacle)."""
    entry_of = [i for i, spec in enumerate(scenario.moving_obstacles) for _ in range(spec.count)]
    motions: list[Motion] = []
    for k, start in enumerate(layout.moving):
        motion = items[entry_of[k]].factory(speed=start.speed, **dict(start.params))
        if isinstance(motion, BindableMotion):
            motion.bind(name=start.name, radius=start.diameter / 2.0, wheel_distance=wheel_distance, dt=dt)
        motion.reset(np.random.default_rng(np.random.SeedSequence([int(seed), 2, k])))
        motions.append(motion)
    return motions


def notify_bump(motion: Motion, other: str) -> None:
    """Tell a :class:`CollisionAwareMotion` that its body bumped into ``other``."""
    if isinstance(motion, CollisionAwareMotion):
        motion.notify_collision(other)



#: ``cast(xs, ys, cosines, sines, ranges)``: distances along rays that see no robot
BlindCast = Callable[[list[float], list[float], list[float], list[float], list[float]], Sequence[float]]


def ray_sensing(motions: Sequence[Motion]) -> list[bool]:
    """Which of ``motions`` are :class:`RaySensingMotion`: checked once per episode (an
    ``isinstance`` against a Protocol costs microseconds), for :func:`obstacle_commands`."""
    return [isinstance(motion, RaySensingMotion) for motion in motions]


def obstacle_commands(world: World, motions: Sequence[Motion], sensing: Sequence[bool], poses: Sequence[Pose],
                      radii: Sequence[float], time: float, cast: BlindCast) -> list[MotorCommand]:
    """Every moving obstacle's command, its motion at ``poses`` on a body of ``radii``.

    The rays of every :class:`RaySensingMotion` (``sensing``, from :func:`ray_sensing`:
    from its body's rim, at the angles it asks for) go to the world in one ``cast``,
    blind to robots; any other motion chooses through ``motion.command(pose, world, time)``.
    """
    requests = [motion.rim_rays(pose) if senses else None  # type: ignore[attr-defined]
                for motion, pose, senses in zip(motions, poses, sensing)]
    xs: list[float] = []
    ys: list[float] = []
    cosines: list[float] = []
    sines: list[float] = []
    ranges: list[float] = []
    ends: list[int] = []
    cos, sin = math.cos, math.sin
    for pose, radius, request in zip(poses, radii, requests):
        if request is not None:
            offsets, max_range = request
            for offset in np.asarray(offsets, dtype=float).tolist():
                c, s = cos(pose.heading + offset), sin(pose.heading + offset)
                xs.append(pose.x + radius * c)
                ys.append(pose.y + radius * s)
                cosines.append(c)
                sines.append(s)
            ranges += [float(max_range)] * (len(xs) - len(ranges))
        ends.append(len(xs))
    found = cast(xs, ys, cosines, sines, ranges) if xs else []
    commands = []
    start = 0
    for motion, pose, senses, request, end in zip(motions, poses, sensing, requests, ends):
        if senses:
            commands.append(motion.command_from_rays(  # type: ignore[attr-defined]
                pose, None if request is None else found[start:end], time))
        else:
            commands.append(motion.command(pose, world, time))
        start = end
    return commands
