"""One error hierarchy for the whole framework.

Every error a user can cause is a :class:`BayesarbError`.  The command line turns
:class:`InputError` (and its subclasses) into exit code 2 with a one-screen message
that names the file, the key path inside it and what is wrong.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
import difflib

__all__ = [
    "BayesarbError",
    "InputError",
    "ModelError",
    "ScenarioError",
    "EvidenceError",
    "ImpossibleEvidenceError",
    "PluginError",
    "UnknownNameError",
    "ExpectationFailed",
    "format_key_path",
    "did_you_mean",
    "quote_hint",
    "name_problem",
    "control_character",
    "printable",
]


_NO_DOCUMENT = object()


def format_key_path(path: Iterable[object], doc: object = _NO_DOCUMENT) -> str:
    """Render a key path such as ``("nodes", 3, "cpt")`` as ``nodes[3].cpt``.

    An integer is a list index (``[3]``); given the document the path walks, an integer
    that is a mapping's key (YAML ``5: ...``) reads as a key, ``sensors.5``, not as an
    index, and a key YAML read as a boolean (which a validator's path holds as 1 or 0)
    reads as the file has it, ``arms.true``."""
    out = ""
    node = doc
    for part in path:
        if isinstance(part, int) and not isinstance(part, bool) and not isinstance(node, Mapping):
            out += f"[{part}]"
        else:
            if isinstance(node, Mapping) and isinstance(part, int):
                part = next((k for k in node if type(k) is bool and k == part), part)
            text = str(part).lower() if isinstance(part, bool) else str(part)
            out += f".{text}" if out else text
        if isinstance(node, Mapping):
            node = node.get(part, _NO_DOCUMENT)
        elif isinstance(node, list) and isinstance(part, int) and -len(node) <= part < len(node):
            node = node[part]
        else:
            node = _NO_DOCUMENT
    return out


def did_you_mean(name: str, choices: Iterable[str]) -> str:
    """Return ``" (did you mean 'x'?)"`` for a close match, or ``""``."""
    matches = difflib.get_close_matches(str(name), list(choices), n=3, cutoff=0.6)
    if not matches:
        return ""
    return " (did you mean " + " or ".join(f"'{m}'" for m in matches) + "?)"


def quote_hint(value: object) -> str:
    """For a name that YAML did not read as a string: what to write instead."""
    if isinstance(value, bool):
        word = "true" if value else "false"
        return f"; unquoted {word} is a boolean in YAML: quote it ('{word}') to mean the name"
    if isinstance(value, (int, float)):
        return "; a number is not a name: quote it to mean the name"
    return ""


def control_character(value: str) -> tuple[int, str] | None:
    """The first control character of ``value`` (C0, DEL, C1) or line or paragraph
    separator, with its position, or ``None``."""
    for i, c in enumerate(value):
        if ord(c) < 32 or 127 <= ord(c) < 160 or c in "\u2028\u2029":
            return i, c
    return None


def printable(text: str) -> str:
    """``text`` with every control character but a line break written as its escape
    (``\\x1b``): a name or a key quoted in a message must not drive the terminal."""
    if control_character(text.replace("\n", " ")) is None:
        return text
    return "".join(c if c == "\n" or control_character(c) is None else repr(c)[1:-1] for c in text)


def name_problem(value: object, forbidden: Iterable[str] = (), *, spaces: bool = False) -> str | None:
    """What is wrong with ``value`` as a name a file gives, or ``None``: a non-empty string
    without a control character (a NUL or an escape sequence would reach the terminal,
    summaries, traces and figures). Unless ``spaces``, a name the command line repeats
    (``--evidence NODE=STATE``, ``--state P,Q``) has no leading or trailing spaces (the
    command line strips them, so such a name could never be given) and no ``forbidden``
    character (one the command line splits at)."""
    if not isinstance(value, str) or not value.strip():
        return f"must be a non-empty string, got {value!r}{quote_hint(value)}"
    bad = control_character(value)
    if bad is not None:
        return f"must not contain a control character ({bad[1]!r} at position {bad[0]})"
    if not spaces and value != value.strip():
        return f"{value!r} has leading or trailing spaces"
    bad_chars = [c for c in forbidden if c in value]
    if bad_chars:
        return f"{value!r} must not contain {bad_chars[0]!r}"
    return None


class BayesarbError(Exception):
    """Base of every error raised by bayesarb."""

    exit_code = 1


class InputError(BayesarbError, ValueError):
    """Bad input from a user: a file, a command-line value, an evidence item.

    ``file`` and ``key_path`` locate the problem; ``str(err)`` gives the whole message.
    """

    exit_code = 2

    def __init__(
        self,
        message: str,
        *,
        file: object | None = None,
        key_path: Sequence[object] | str | None = None,
    ) -> None:
        self.problem = message
        self.file = None if file is None else str(file)
        if key_path is None or isinstance(key_path, str):
            self.key_path = key_path or ""
        else:
            self.key_path = format_key_path(key_path)
        super().__init__(self._render())

    #: a message longer than this (a 100,000-character value quoted in it) keeps its start and
    #: its end, which says what would be right ("did you mean", "known: ...")
    MAX_PROBLEM = 2000

    def _render(self) -> str:
        problem = self.problem
        if len(problem) > self.MAX_PROBLEM:
            head, tail = problem[:1200], problem[-600:]
            problem = f"{head} ... ({len(problem) - 1800:,} characters left out) ... {tail}"
        where = []
        if self.file:
            where.append(self.file)
        if self.key_path:
            where.append(self.key_path)
        prefix = ": ".join(where)
        return printable(f"{prefix}: {problem}" if prefix else problem)


class ModelError(InputError):
    """A Bayesian network or behavior network file is invalid."""


class ScenarioError(InputError):
    """A scenario file is invalid (schema or geometry)."""


class EvidenceError(InputError):
    """Evidence names an unknown node or state, or has a wrong shape."""


class ImpossibleEvidenceError(EvidenceError):
    """The evidence has probability zero under the model: no posterior exists."""


class PluginError(BayesarbError):
    """A plugin failed to load or registered an invalid or clashing item."""

    exit_code = 2


class UnknownNameError(InputError, KeyError):
    """A name (plugin item, node, module, ...) that is not known, with suggestions."""

    def __init__(self, kind: str, name: str, choices: Iterable[str], **where: object) -> None:
        choices = sorted(choices)
        self.kind = kind
        self.name = name
        self.choices = choices
        hint = did_you_mean(name, choices)
        known = ", ".join(choices) if choices else "none"
        super().__init__(f"unknown {kind} '{name}'{hint}; known: {known}", **where)  # type: ignore[arg-type]

    def __str__(self) -> str:  # KeyError would quote the message
        return self._render()


class ExpectationFailed(BayesarbError):
    """A run completed but did not meet its scenario's ``expect:`` block (exit 1)."""

    exit_code = 1
