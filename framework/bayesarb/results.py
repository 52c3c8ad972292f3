"""Starting a run in a results folder that may hold an earlier run's results.

The completeness rule and its marker live in :mod:`bayesarb.fileio`
(:func:`~bayesarb.fileio.mark_incomplete`, :func:`~bayesarb.fileio.results_incomplete`):
a folder is complete when it holds ``summary.json`` and no ``INCOMPLETE`` marker.
:func:`begin` is what every command that writes a results folder does first: create the
folder, mark it incomplete, and only then remove the files an earlier finished run left
(its summary and what derives from it). An interruption at any moment therefore leaves
either the earlier complete folder untouched or a marked one, never an old summary
beside new trials.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable
from pathlib import Path

from .errors import InputError
from .fileio import SUMMARY_FILE, mark_incomplete

__all__ = ["begin"]


def begin(folder: str | os.PathLike[str], command: str, stale: Iterable[str] = ()) -> Path:
    """Mark ``folder`` incomplete (creating it), then remove ``summary.json`` and ``stale``."""
    path = Path(folder)
    try:
        if path.exists() and not path.is_dir():
            raise InputError("--out must be a directory; a file of that name exists", file=path)
        path.mkdir(parents=True, exist_ok=True)
        mark_incomplete(path, f"bayesarb {command} started writing here and has not finished")
        for name in (SUMMARY_FILE, *stale):
            target = path / name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)
            else:
                target.unlink(missing_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write results: {exc.strerror or exc}", file=path) from None
    return path
