"""Results folders that do not lie: complete and consistent, or marked incomplete.

A command that writes a results folder (``compare --out``, ``sweep --out``) first puts
an ``INCOMPLETE`` marker in it and removes what an earlier finished run left there
(its ``summary.json`` and the files derived from it), then writes, and removes the
marker only after its last file (the summary) is in place. A folder is *complete* when
it has a ``summary.json`` and no marker; ``bayesarb plot`` draws only complete folders.
An interruption at any moment therefore leaves either the old complete folder (before
the marker) or a marked one, never an old summary beside new trials.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from .errors import InputError
from .fileio import atomic_write_text

__all__ = ["MARKER", "SUMMARY", "begin", "finish", "is_complete", "require_complete"]

MARKER = "INCOMPLETE"
SUMMARY = "summary.json"


def begin(folder: str | os.PathLike[str], command: str, stale: Iterable[str] = ()) -> Path:
    """Mark ``folder`` incomplete (creating it), then remove ``summary.json`` and ``stale``."""
    path = Path(folder)
    try:
        if path.exists() and not path.is_dir():
            raise InputError("--out must be a directory; a file of that name exists", file=path)
        path.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path / MARKER, f"written by 'bayesarb {command}' while it runs; removed when the "
                                         "folder is complete. A folder holding this file is not a finished result.\n")
        for name in (SUMMARY, *stale):
            target = path / name
            if target.is_dir():
                for child in sorted(target.rglob("*"), reverse=True):
                    child.rmdir() if child.is_dir() else child.unlink()
                target.rmdir()
            else:
                target.unlink(missing_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write results: {exc.strerror or exc}", file=path) from None
    return path


def finish(folder: str | os.PathLike[str]) -> None:
    """Mark ``folder`` complete: call after its summary is written."""
    (Path(folder) / MARKER).unlink(missing_ok=True)


def is_complete(folder: str | os.PathLike[str]) -> bool:
    path = Path(folder)
    return (path / SUMMARY).is_file() and not (path / MARKER).exists()


def require_complete(folder: str | os.PathLike[str], hint: str = "") -> None:
    """Raise :class:`InputError` (exit 2) unless ``folder`` is a complete results folder."""
    path = Path(folder)
    if not path.exists():
        raise InputError("results folder not found", file=path)
    if not path.is_dir():
        raise InputError("not a folder (give the folder a command's --out wrote)", file=path)
    if (path / MARKER).exists():
        raise InputError("incomplete results: the run writing this folder was interrupted or is still running"
                         + (f"; {hint}" if hint else ""), file=path)
    if not (path / SUMMARY).is_file():
        raise InputError("not found: not a finished results folder" + (f"; {hint}" if hint else ""),
                         file=path / SUMMARY)
