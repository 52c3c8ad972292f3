"""``bayesarb replay``: one trial's episode, its arms side by side, as a self-contained
interactive HTML page (``--out``) and/or an animation for slides and papers (``--gif``)."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from ..errors import InputError
from ..fileio import atomic_write_text, check_output_file, parse_name_list
from ..replay import animation_writer, load_replay, write_animation
from ..replay_page import render_page


def run(args: argparse.Namespace) -> int:
    if not args.out and not args.gif:
        raise InputError("nothing to write: give --out PAGE.html and/or --gif ANIM.gif (or .mp4)")
    arms = parse_name_list(args.arms, "--arms", "arm", "baseline,proposed") if args.arms is not None else None
    if arms == []:
        raise InputError("--arms needs at least one arm name, e.g. --arms baseline,proposed", key_path="--arms")
    for option in ("--out", "--gif"):  # before any work, and never onto what is replayed
        if getattr(args, option[2:]):
            _check_output(getattr(args, option[2:]), option, Path(args.source))
    if args.gif:
        animation_writer(args.gif)  # a .bmp is refused before the traces are read
    started = time.perf_counter()
    doc = load_replay(args.source, seed=args.seed, arms=arms)
    arms_text = ", ".join(f"{ep['arm']} ({ep['ticks']} ticks, {ep['outcome']})" for ep in doc["episodes"])
    seed = "seed unknown (the trace's name and summary do not say)" if doc["seed"] is None else f"seed {doc['seed']}"
    print(f"{doc['scenario']}: {seed}: {arms_text}")
    if args.out:
        out = Path(args.out)
        page = render_page(doc)
        atomic_write_text(out, page)
        print(f"wrote {out} ({len(page.encode('utf-8')) / 1e6:.2f} MB, {time.perf_counter() - started:.2f} s); "
              "open it in a browser, no server needed")
    if args.gif:
        path, frames = write_animation(doc, args.gif, every=args.every)
        print(f"wrote {path} ({frames} frames)")
    return 0


def _check_output(written: str, option: str, source: Path) -> None:
    """``out`` can be written, and is neither the trace replayed nor a results file
    (``.json``/``.jsonl``) of the folder replayed: writing the page or the animation
    there would destroy what it shows."""
    out = check_output_file(written, option)
    target, src = out.resolve(), source.resolve()
    if target == src or (src.is_dir() and src in target.parents and target.suffix.lower() in (".json", ".jsonl")):
        raise InputError(f"would overwrite {target.relative_to(src) if target != src else 'the trace'} of the "
                         "results being replayed; write it elsewhere", file=out, key_path=option)
