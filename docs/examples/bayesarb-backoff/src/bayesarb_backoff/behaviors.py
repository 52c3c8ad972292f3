"""The ``back_off`` behavior: reverse, then reverse turning away from what was hit."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from bayesarb.interfaces import Behavior, MotorCommand

__all__ = ["BackOff"]


class BackOff(Behavior):
    """Reverse straight for ``reverse_ticks`` control steps after a contact, then keep
    reversing along an arc that swings the front away from the contact.

    The side comes from the ``bumper`` readings (left, right) when they differ, else from
    the IR readings (sensors 0-2 left against 3-5 right). A contact on the left turns the
    robot clockwise; on the right, anticlockwise. ``reverse`` and ``turn`` are fractions
    of the top speed. Backing out straight first keeps the tail's arc clear of what
    was hit.

    The behavior keeps the time since the last contact: the control loop keeps running
    the last selected behavior while the network selects nothing, and the manoeuvre must
    go on from where it is.
    """

    name = "back_off"
    preconditions = ("bumped",)
    add = ("avoid_obstacle", "nothing")
    delete = ("bumped",)

    def __init__(self, reverse: float = 0.6, turn: float = 0.2, reverse_ticks: int = 2) -> None:
        self.reverse = float(reverse)
        self.turn = float(turn)
        self.reverse_ticks = int(reverse_ticks)
        self._since_contact = 0
        self._side = "left"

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
        bumper = readings.get("bumper")
        if bumper is None or float(np.max(bumper, initial=0.0)) > 0.5:
            self._since_contact = 0
            self._side = self.contact_side(readings)
        self._since_contact += 1
        back = -self.reverse * max_speed
        if self._since_contact <= self.reverse_ticks:
            return MotorCommand(back, back)
        # then reverse along an arc: the front swings away from the contact; heading
        # rate = (right - left) / wheel distance, so right < left turns clockwise
        spin = self.turn * max_speed
        if self._side == "left":
            return MotorCommand(back + spin, back - spin)
        return MotorCommand(back - spin, back + spin)
