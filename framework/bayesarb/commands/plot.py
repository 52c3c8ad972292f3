"""``bayesarb plot``: the paper's Figures 2–5 as PNGs from ``compare --out`` folders."""

from __future__ import annotations

import argparse
import sys

from ..plotting import plot_results


def run(args: argparse.Namespace) -> int:
    from ..arms import parse_arm_list

    pair = parse_arm_list(getattr(args, "arms", None)) or ["baseline", "proposed"]
    written, notes = plot_results(args.results, args.out, getattr(args, "same_direction", None) or (), pair)
    for path in written:
        print(f"wrote {path}")
    for note in notes:
        print(note, file=sys.stderr)
    return 0
