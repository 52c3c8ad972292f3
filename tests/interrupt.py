"""Spawning a command that a test then interrupts with Ctrl-C (SIGINT)."""

from __future__ import annotations

import signal


def default_ctrl_c() -> None:
    """A ``preexec_fn``: the child takes SIGINT the default way. A test run started with
    SIGINT ignored (a background job of a non-interactive shell, ``nohup``, ``make test &``)
    passes that on through ``exec``, and the child would then never see the Ctrl-C the
    test sends it."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
