"""Keep the Bullet C library's chatter ("pybullet build time: ...", "argv[0]=") out of
the user's output.

The C library writes with ``printf`` to file descriptors 1 and 2, below Python's
``sys.stdout``; so the descriptors themselves are pointed at ``/dev/null`` for the
duration, and the C stdio buffers are flushed *before* they are restored — otherwise a
buffered banner (stdout is block-buffered when it is a pipe) would be written later,
after the restore, and appear anyway.
"""

from __future__ import annotations

import ctypes
import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager

__all__ = ["quiet_c_output"]


def _c_flush() -> None:
    try:
        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError):  # no libc symbol table (exotic platforms): nothing to flush
        pass


@contextmanager
def quiet_c_output() -> Iterator[None]:
    """Silence C-level writes to fd 1 and 2 inside the block (Python's too)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (AttributeError, ValueError, OSError):
            pass
    saved: list[tuple[int, int]] = []
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        yield
        return
    try:
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(devnull, fd)
            except OSError:  # the descriptor is closed: nothing to protect
                pass
        yield
    finally:
        _c_flush()
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)
