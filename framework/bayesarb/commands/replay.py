"""``bayesarb replay``: one trial's episode, its arms side by side, as a self-contained
interactive HTML page (``--out``) and/or an animation for slides and papers (``--gif``)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import InputError
from ..fileio import atomic_write_text
from ..replay import load_replay, write_animation
from ..replay_page import render_page


def run(args: argparse.Namespace) -> int:
    if not args.out and not args.gif:
        raise InputError("nothing to write: give --out PAGE.html and/or --gif ANIM.gif (or .mp4)")
    arms = [a.strip() for a in args.arms.split(",") if a.strip()] if args.arms else None
    if args.arms is not None and not arms:
        raise InputError("--arms needs at least one arm name, e.g. --arms baseline,proposed", key_path="--arms")
    started = time.perf_counter()
    doc = load_replay(args.source, seed=args.seed, arms=arms)
    arms_text = ", ".join(f"{ep['arm']} ({ep['ticks']} ticks, {ep['outcome']})" for ep in doc["episodes"])
    seed = "seed unknown (the trace's name and summary do not say)" if doc["seed"] is None else f"seed {doc['seed']}"
    print(f"{doc['scenario']}: {seed}: {arms_text}")
    if args.out:
        out = Path(args.out)
        if out.is_dir():
            raise InputError("--out must be a file (PAGE.html); a folder of that name exists", file=out)
        page = render_page(doc)
        atomic_write_text(out, page)
        print(f"wrote {out} ({len(page.encode('utf-8')) / 1e6:.2f} MB, {time.perf_counter() - started:.2f} s); "
              "open it in a browser, no server needed")
    if args.gif:
        path, frames = write_animation(doc, args.gif, every=args.every)
        print(f"wrote {path} ({frames} frames)")
    return 0
