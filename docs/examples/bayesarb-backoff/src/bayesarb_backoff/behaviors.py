"""The ``back_off`` behavior: reverse and turn away from what was hit."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from bayesarb.interfaces import Behavior, MotorCommand

__all__ = ["BackOff"]


class BackOff(Behavior):
    """Drive backwards while turning the front away from the contact.

    The side comes from the ``bumper`` readings (left, right) when present, else from the
    IR readings (sensors 0-2 left against 3-5 right). With the contact on the left the
    robot reverses turning clockwise (its front swings right); on the right,
    anticlockwise. ``reverse`` and ``turn`` are fractions of the top speed.
    """

    name = "back_off"
    preconditions = ("bumped",)
    add = ("avoid_obstacle", "nothing")
    delete = ("bumped",)

    def __init__(self, reverse: float = 0.6, turn: float = 0.3) -> None:
        self.reverse = float(reverse)
        self.turn = float(turn)

    @staticmethod
    def contact_side(readings: Mapping[str, np.ndarray]) -> str:
        """``"left"`` or ``"right"``: where the obstacle is (ties: left)."""
        bumper = readings.get("bumper")
        if bumper is not None and float(np.sum(bumper)) > 0 and bumper[0] != bumper[1]:
            return "left" if bumper[0] > bumper[1] else "right"
        ir = readings.get("ir")
        if ir is not None and len(ir) >= 6:
            return "left" if float(np.sum(ir[0:3])) >= float(np.sum(ir[3:6])) else "right"
        return "left"

    def command(self, readings: Mapping[str, np.ndarray], max_speed: float) -> MotorCommand:
        back = -self.reverse * max_speed
        spin = self.turn * max_speed
        # heading rate = (right - left) / wheel distance: right < left turns clockwise
        if self.contact_side(readings) == "left":
            return MotorCommand(back + spin, back - spin)
        return MotorCommand(back - spin, back + spin)
