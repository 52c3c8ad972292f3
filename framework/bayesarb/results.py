"""Starting a run in a results folder that may hold an earlier run's results.

The completeness rule and its marker live in :mod:`bayesarb.fileio`
(:func:`~bayesarb.fileio.mark_incomplete`, :func:`~bayesarb.fileio.results_incomplete`):
a folder is complete when it holds ``summary.json`` and no ``INCOMPLETE`` marker.
:func:`begin` is what every command that writes a results folder does first: create the
folder, mark it incomplete, and only then remove the files an earlier finished run left
(its summary and what derives from it). An interruption at any moment therefore leaves
either the earlier complete folder untouched or a marked one, never an old summary
beside new trials.

A folder holds one command's results. :func:`check` (called before any work) refuses to
write a run into a comparison's folder, a comparison into a sweep's, and so on: the new
summary would replace the other's and, for a comparison, its start would delete the
other's ``trials.jsonl``. It refuses as well a folder that holds a ``summary.json`` or a
``traces`` folder but no command's results (no signature file, no ``INCOMPLETE``
marker): those are someone else's files. A rerun of the same command replaces its own
results.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterable
from pathlib import Path

from .errors import InputError
from .fileio import INCOMPLETE_MARKER, SUMMARY_FILE, check_output_dir, mark_incomplete

__all__ = ["begin", "check", "written_by"]

#: the file that tells which command wrote a results folder, in the order they are asked
_SIGNATURES: tuple[tuple[str, str], ...] = (("sweep.json", "sweep"), ("trials.jsonl", "compare"),
                                            ("trials.partial.jsonl", "compare"), ("trace.jsonl", "run"))


def _signatures(path: Path) -> list[tuple[str, str]]:
    """The signature files in ``path`` (none when it is no folder), with their commands, in
    :data:`_SIGNATURES`'s order."""
    return [(name, command) for name, command in _SIGNATURES if (path / name).exists()] if path.is_dir() else []


def written_by(folder: str | os.PathLike[str]) -> str | None:
    """The command whose results ``folder`` holds (``run``, ``compare``, ``sweep``), or None."""
    present = _signatures(Path(folder))
    return present[0][1] if present else None


def check(folder: str | os.PathLike[str], command: str, option: str = "--out") -> Path:
    """Before any work: ``folder`` can be written (:func:`~bayesarb.fileio.check_output_dir`)
    and holds no other command's results."""
    path = check_output_dir(folder, option)
    present = _signatures(path)
    foreign = [name for name in (SUMMARY_FILE, "traces") if (path / name).exists()] if path.is_dir() else []
    if not present and foreign and not (path / INCOMPLETE_MARKER).exists():
        # no command's results are here (no signature, no marker of a run that stopped early):
        # these are someone else's files, which begin() would replace or delete
        raise InputError(f"the folder holds {' and '.join(foreign)} that no bayesarb command wrote (no "
                         f"{', '.join(name for name, _ in _SIGNATURES)} beside it); the results of {command} "
                         "would replace or delete them: choose a new or empty folder", file=path, key_path=option)
    odd = [name for name, _ in present if not (path / name).is_file()]
    if odd:  # begin() would mark the folder and drop the old summary, and then fail writing here
        raise InputError(f"{odd[0]} in the folder is not a regular file: remove it or choose another folder",
                         file=path, key_path=option)
    if present and present[0][1] != command:
        signature, other = present[0]
        raise InputError(f"the folder holds the results of 'bayesarb {other}' ({signature}); the results of "
                         f"{command} would replace its summary.json: choose another folder",
                         file=path, key_path=option)
    return path


def begin(folder: str | os.PathLike[str], command: str, stale: Iterable[str] = ()) -> Path:
    """Mark ``folder`` incomplete (creating it), then remove ``summary.json`` and ``stale``."""
    path = check(folder, command)  # again at the moment of writing: the folder may have changed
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
