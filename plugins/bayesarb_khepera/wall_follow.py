"""The ``wall_follow`` behavior: follow an obstacle's boundary (the Bug family's wall mode).

A light-follower plus turns cannot leave a wall that stands between the robot and the
light: it turns off the wall, the light pulls it back, and it dithers there. Bug
algorithms (Lumelsky and Stepanov) follow the boundary instead until the way to the goal
is free again. Here the behavior keeps the boundary on one side at a set IR reading and
goes round wall ends and corners; *when* to stop is the network's choice, made on the
perception's ``light_blocked``/``light_free`` propositions (``khepera`` perception,
``light_blocked: true``: an obstacle toward the light, or the light not yet brighter than
where the wall was met, the Bug2 leaving rule). ``bayesarb:walls_bn`` runs it beside the
paper's four behaviors.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from bayesarb.interfaces import Behavior, MotorCommand

from ._params import in_range
from .sensors import light_bearing

__all__ = ["WallFollow"]


class WallFollow(Behavior):
    """Follow the boundary with it on one side until the network selects another behavior.

    The side is chosen when the behavior is selected (``side: auto``): the wall is kept
    on the side where the front half reads it nearer (the smaller turn, which keeps the
    robot heading about where the light pulled it), and when both sides read it alike
    (within ``lost_level``), on the side away from the light's bearing (the light to the
    left: turn left, the wall on the right). Each tick, on the wall's side ``s``:

    * something ahead (IR of the two front sensors above ``front_level``, or the
      wall-side diagonal with the free side clear): rotate in place away from the wall;
    * a side or diagonal sensor above ``touch_level``: rotate in place away from it;
    * something close on the free side (its front-side sensor above ``front_level``, its
      side sensor above ``side_guard``), whether or not the wall side is close too (a
      narrow passage): drive on at half speed, steering toward the side that reads
      farther (rotating there would swing between the two sides and never get through);
    * the wall seen (side or front-side sensor above ``lost_level``): drive at ``speed``
      and steer to hold the larger of the two at ``target`` (``gain`` per 1023 of error);
    * nothing seen on that side (a wall end or an outer corner): arc toward that side,
      the inner wheel at ``curl`` of the outer, round the end at about the wall's
      distance.

    Args:
        side: ``auto`` (default), ``left`` or ``right``: where the wall is kept.
        target: the IR reading held on the wall's side (default 300, about 25 mm).
        front_level: the front reading that makes it turn away in place (250).
        lost_level: below this on the wall's side, the wall is lost (40).
        gain: steering per unit of error, in full-scale units (default 2).
        speed: forward speed as a fraction of ``max_speed`` (1.0).
        curl: inner wheel / outer wheel while going round an end (0.25).
        side_guard: the free side's sensor reading that makes it slow and centre (600).
        touch_level: a side or diagonal reading this high (about 12 mm) makes it rotate
            in place away from that side (850).
    """

    name = "wall_follow"
    preconditions = ("light_blocked",)
    add = ("light_free",)
    delete = ()

    def __init__(self, side: str = "auto", target: float = 300.0, front_level: float = 250.0,
                 lost_level: float = 40.0, gain: float = 2.0, speed: float = 1.0, curl: float = 0.25,
                 side_guard: float = 600.0, touch_level: float = 850.0) -> None:
        if side not in ("auto", "left", "right"):
            raise ValueError(f"side must be 'auto', 'left' or 'right', got {side!r}")
        self.side = side
        self.target = in_range("target", target, 0, 1023)
        self.front_level = in_range("front_level", front_level, 0, 2046)
        self.lost_level = in_range("lost_level", lost_level, 0, 1023)
        self.gain = in_range("gain", gain, 0, 1e3)
        self.speed = in_range("speed", speed, 0, 1)
        self.curl = in_range("curl", curl, -1, 1)
        self.side_guard = in_range("side_guard", side_guard, 0, 2046)
        self.touch_level = in_range("touch_level", touch_level, 0, 2046)
        self._wall_side = 0.0  # +1 the wall on the left, -1 on the right; 0 = choose now

    def reset(self) -> None:
        self._wall_side = 0.0

    def on_selected(self) -> None:
        self._wall_side = 0.0

    def _choose_side(self, readings: Mapping[str, np.ndarray]) -> float:
        if self.side != "auto":
            return 1.0 if self.side == "left" else -1.0
        ir = np.asarray(readings["ir"], dtype=float)
        left, right = float(ir[:3].sum()), float(ir[3:6].sum())
        if abs(left - right) > self.lost_level:
            return 1.0 if left > right else -1.0  # the wall nearer on the left: keep it there
        light = readings.get("light")
        bearing = light_bearing(light) if light is not None else 0.0
        return -1.0 if bearing > 0.0 else 1.0  # light to the left: turn left, the wall on the right

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        if self._wall_side == 0.0:
            self._wall_side = self._choose_side(readings)
        s = self._wall_side
        ir = np.asarray(readings["ir"], dtype=float).tolist()
        side_i, diag_i, other_diag, other_side = (0, 1, 4, 5) if s > 0 else (5, 4, 1, 0)
        spin = 0.5 * max_speed
        v = self.speed * max_speed
        wall_close = ir[diag_i] > self.front_level
        free_close = ir[other_diag] > self.front_level or ir[other_side] > self.side_guard
        if max(ir[2], ir[3]) > self.front_level or (wall_close and not free_close):
            return MotorCommand(s * spin, -s * spin)  # away from the wall: right when it is on the left
        left, right = max(ir[0], ir[1]), max(ir[4], ir[5])
        if max(left, right) > self.touch_level:
            # nearly touching: rotate (which never collides) away from the nearer side
            return MotorCommand(spin, -spin) if left >= right else MotorCommand(-spin, spin)
        if free_close:
            # close on both sides (a narrow passage) or on the free side only: drive on at
            # half speed, steering toward the side that reads farther (centring)
            push = (ir[other_diag] + ir[other_side] - ir[diag_i] - ir[side_i]) / 1023.0
            turn = max(-1.0, min(1.0, self.gain * push)) * 0.5 * v
            return MotorCommand(0.5 * v - s * turn, 0.5 * v + s * turn)
        seen = max(ir[side_i], ir[diag_i])
        if seen < self.lost_level:
            outer, inner = v, self.curl * v
            return MotorCommand(inner, outer) if s > 0 else MotorCommand(outer, inner)
        # error > 0: too far, steer toward the wall (toward +s)
        turn = max(-1.0, min(1.0, self.gain * (self.target - seen) / 1023.0)) * v
        left, right = v - s * turn, v + s * turn
        scale = max(1.0, abs(left) / max_speed, abs(right) / max_speed)
        return MotorCommand(left / scale, right / scale)
