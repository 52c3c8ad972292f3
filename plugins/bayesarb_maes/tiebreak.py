"""``maes-fixed-ties``: the ``maes`` dynamics with ties kept broken the same way.

In ``maes`` the selected module's activation is reset to 0, so of two modules with the
same preconditions and links (the paper network's Turn Left and Turn Right) the other one
wins the next tick: with β ≡ 0 the robot alternates between them. Here every executable
module that was tied with the winner (within :data:`~bayesarb_maes.dynamics.TIE_TOLERANCE`)
is reset with it, so the tie recurs and the fixed order (the first (behavior, module
name), as in ``maes``) wins it again: the baseline that "kept turning" one way, which is
how the paper describes its own baseline. Everything else is ``maes``.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from typing import ClassVar

from bayesarb.interfaces import TickRecord

from .dynamics import TIE_TOLERANCE, MaesNetwork

__all__ = ["FixedTieMaesNetwork"]


class FixedTieMaesNetwork(MaesNetwork):
    """:class:`MaesNetwork` whose winner reset also resets the modules tied with it."""

    name: ClassVar[str] = "maes-fixed-ties"

    def step(self, state: Collection[str], bias: Mapping[str, float] | None = None) -> TickRecord:
        record = super().step(state, bias)
        winner = record.selected
        if winner is None:
            return record
        best = record.activation[winner]
        floor = best - TIE_TOLERANCE * max(1.0, abs(best))
        tied = [self.index[m] for m, a in record.activation.items()
                if m != winner and record.executable[m] and a >= floor]
        if tied:
            carried = self.activation.copy()
            carried[tied] = 0.0
            self.activation = carried
            # the record's "carried" component is what the next tick starts from: keep it true
            record.components._arrays["carried"] = carried  # type: ignore[attr-defined]
        return record
