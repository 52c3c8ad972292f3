"""``bayesarb plot``: the paper's Figures 2–5 as PNGs from ``compare --out`` folders, or
success-rate curves and heat maps from a ``sweep --out`` folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import InputError
from ..fileio import check_output_dir, results_incomplete


def run(args: argparse.Namespace) -> int:
    folder = Path(args.results)
    if (folder / "sweep.json").is_file():
        from ..sweep_plots import plot_sweep

        why = results_incomplete(folder)
        if why is not None:
            raise InputError(f"{why}; continue the sweep with: bayesarb sweep SWEEP_FILE --out {folder} --resume",
                             file=folder)
        if getattr(args, "same_direction", None):
            raise InputError("--same-direction takes compare folders, not a sweep", key_path="same-direction")
        if getattr(args, "arms", None) is not None:  # it was ignored: the curves show every arm
            raise InputError("--arms picks the two arms of a comparison's per-trial figures; a sweep's figures "
                             "show every arm of the sweep", key_path="--arms")
        written, notes = plot_sweep(folder, check_output_dir(args.out) if args.out else folder)
    else:
        from ..plotting import plot_results

        from ..arms import parse_arm_list

        pair = parse_arm_list(getattr(args, "arms", None)) or ["baseline", "proposed"]
        written, notes = plot_results(args.results, args.out, getattr(args, "same_direction", None) or (), pair)
    for path in written:
        print(f"wrote {path}")
    for note in notes:
        print(note, file=sys.stderr)
    return 0
