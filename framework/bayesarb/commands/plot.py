"""``bayesarb plot``: the paper's Figures 2–5 as PNGs from ``compare --out`` folders, or
success-rate curves and heat maps from a ``sweep --out`` folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..results import require_complete


def run(args: argparse.Namespace) -> int:
    folders = [args.results, *(getattr(args, "same_direction", None) or ())]
    # every folder is checked before anything is drawn: no figures from a half-finished run
    for folder in folders:
        require_complete(folder, hint="rerun the command that writes it (a sweep: bayesarb sweep ... --resume)")
    if (Path(args.results) / "sweep.json").is_file():
        from ..sweep_plots import plot_sweep

        written, notes = plot_sweep(args.results, args.out)
    else:
        from ..plotting import plot_results

        written, notes = plot_results(args.results, args.out, getattr(args, "same_direction", None) or ())
    for path in written:
        print(f"wrote {path}")
    for note in notes:
        print(note, file=sys.stderr)
    return 0
