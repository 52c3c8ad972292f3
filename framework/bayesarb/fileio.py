"""Reading input files with clear errors, one YAML loader, output locations checked
before any work, results folders that say whether they are complete, and atomic writes.

Every input file goes through :func:`read_text`: a regular file (not a FIFO, a device
or a directory), at most the ``file size`` limit, UTF-8 text. Every YAML document goes
through :func:`load_yaml`, a YAML 1.2-style loader: unquoted ``yes``/``no``/``on``/``off``
stay the strings written (only ``true``/``false`` are booleans), ``012`` is twelve,
merge keys (``<<: *base``) work, a duplicate key is an error, and a document whose
aliases expand past the ``YAML nodes`` limit is refused before it is built.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
import sys
import tempfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import yaml

from .errors import InputError
from .limits import limit

__all__ = [
    "regular_file",
    "symlink_loop",
    "read_text",
    "load_yaml",
    "parse_number",
    "parse_name_list",
    "check_output_dir",
    "check_output_file",
    "INCOMPLETE_MARKER",
    "mark_incomplete",
    "mark_complete",
    "results_incomplete",
    "atomic_write_text",
    "atomic_write_json",
    "atomic_write_jsonl",
]

_KIND_OF_MODE = (
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISSOCK, "a socket"),
)


def symlink_loop(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a symbolic link that leads back to itself: ``exists()`` says no,
    ``Path.resolve()`` raises RuntimeError, and writing through it fails."""
    try:
        os.stat(path)
    except OSError as exc:
        return exc.errno == errno.ELOOP
    return False


def regular_file(path: str | os.PathLike[str], error: type[InputError] = InputError) -> os.stat_result:
    """``os.stat`` of ``path``, which must be a regular file: else ``error`` saying what it is
    (not found, a directory, a FIFO, a device). Nothing is opened, so nothing blocks."""
    path = Path(path)
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise error("file not found", file=path) from None
    except NotADirectoryError:
        raise error("file not found (a part of the path is a file, not a directory)", file=path) from None
    except OSError as exc:
        raise error(f"cannot read: {exc.strerror or exc}", file=path) from None
    if stat.S_ISDIR(info.st_mode):
        raise error("is a directory, not a file", file=path)
    if not stat.S_ISREG(info.st_mode):
        kind = next((name for test, name in _KIND_OF_MODE if test(info.st_mode)), "not a regular file")
        raise error(f"is {kind}, not a regular file", file=path)
    return info


def read_text(path: str | os.PathLike[str], error: type[InputError] = InputError) -> str:
    """The text of a regular file of at most the ``file size`` limit, decoded as UTF-8.

    Every failure is ``error`` naming the file: not found, a directory, not a regular
    file (FIFOs and devices are refused before they are opened, so nothing blocks or
    reads forever), too large, UTF-16/UTF-32 text, NUL bytes, or bytes that are not UTF-8.
    A UTF-8 byte-order mark is dropped.
    """
    path = Path(path)
    info = regular_file(path, error)
    size_limit = limit("file size")
    size_limit.check(info.st_size, what="the file size", file=path)
    bound = size_limit.value
    try:
        with open(path, "rb") as fh:
            # the file may have grown since stat: read on to the bound, never asking for the
            # bound itself at once (a raised limit would allocate it)
            chunks, total = [], 0
            while total <= bound:
                chunk = fh.read(min(bound + 1 - total, 1 << 20))
                if not chunk:
                    break
                chunks.append(chunk)
                total += len(chunk)
            raw = b"".join(chunks)
    except OSError as exc:
        raise error(f"cannot read: {exc.strerror or exc}", file=path) from None
    size_limit.check(len(raw), what="the file size", file=path)
    return decode_text(raw, path, error)


_UTF16_32_BOMS = (
    (b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
    (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16"),
)


def decode_text(raw: bytes, path: object, error: type[InputError] = InputError) -> str:
    """UTF-8 bytes to text, with a message that says what the bytes are when they are not."""
    for bom, name in _UTF16_32_BOMS:
        if raw.startswith(bom):
            raise error(f"is {name} text; save it as UTF-8", file=path)
    if raw.startswith(b"\xef\xbb\xbf"):
        raw = raw[3:]
    nul = raw.find(b"\x00")
    if nul >= 0:
        head = raw[:200]
        # UTF-16 without a byte-order mark: ASCII text with every other byte NUL
        if len(head) >= 4 and (head[1::2].count(0) >= len(head) // 4 or head[0::2].count(0) >= len(head) // 4):
            raise error("looks like UTF-16 text (every other byte is NUL); save it as UTF-8", file=path)
        raise error(f"not a text file (a NUL byte at byte {nul})", file=path)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[:exc.start].count(b"\n") + 1
        raise error(f"not UTF-8 text (byte {exc.start}, line {line}: {raw[exc.start:exc.start + 1]!r}); "
                    "save it as UTF-8", file=path) from None


# -- YAML -----------------------------------------------------------------------------

_Base: Any = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml parses several times faster


class _Loader(_Base):  # type: ignore[misc]  # libyaml's loader where there is one: a base of type Any
    """A safe loader with the YAML 1.2 core schema's scalars, merge keys and unique keys."""

    yaml_implicit_resolvers: dict = {}  # replaced, not inherited: YAML 1.1's yes/no/on/off are strings here


_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
                    r"|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$")
for _tag, _regexp, _first in (
    ("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), "tTfF"),
    ("tag:yaml.org,2002:null", re.compile(r"^(?:~|null|Null|NULL|)$"), ["~", "n", "N", ""]),
    ("tag:yaml.org,2002:int", _INT, "-+0123456789"),
    ("tag:yaml.org,2002:float", _FLOAT, "-+0123456789."),
    ("tag:yaml.org,2002:merge", re.compile(r"^(?:<<)$"), "<"),
):
    _Loader.add_implicit_resolver(_tag, _regexp, list(_first))


_DECIMAL = re.compile(r"^[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?$")


def parse_number(text: str) -> float | None:
    """A number on the command line written as in an input file (``0.5``, ``1e-3``,
    ``-2``), or ``None``: Python's ``float`` would also take ``1_0`` (ten), ``inf`` or
    ``nan``, which no file may hold."""
    text = text.strip()
    return float(text) if _DECIMAL.match(text) else None


def parse_name_list(text: str, option: str, what: str, example: str) -> list[str]:
    """A comma-separated list of names on the command line (``--state P,Q``), stripped;
    an empty text is the empty list. An empty item (``P,,Q``, ``,``, a trailing comma) or
    a name given twice is bad input naming ``option``: a slip in the list, not a choice."""
    names = [n.strip() for n in text.split(",")] if text.strip() else []
    for i, name in enumerate(names):
        if not name:
            raise InputError(f"item {i + 1} of {text!r} is empty; give {what} names separated by commas, "
                             f"e.g. {option} {example}", key_path=option)
        if name in names[:i]:
            raise InputError(f"{what} '{name}' is given twice in {text!r}", key_path=option)
    return names


#: the largest integer a file may hold: beyond it no number converts to a float (every
#: count, seed and size in an input is far below it)
MAX_INTEGER = int(sys.float_info.max)


def _construct_int(loader: Any, node: yaml.ScalarNode) -> int:
    value = loader.construct_scalar(node)
    digits = value.lstrip("+-")
    base = 8 if digits.startswith("0o") else 16 if digits.startswith("0x") else 10  # YAML 1.2: 012 is twelve
    digits = digits[2:] if base != 10 else digits
    # bounded before int() reads it: Python refuses more than 4,300 decimal digits with a ValueError
    number = int(digits, base) if len(digits.lstrip("0")) <= 310 else MAX_INTEGER + 1
    if number > MAX_INTEGER:
        raise yaml.constructor.ConstructorError(
            None, None, f"the integer {value[:20]}... ({len(digits):,} digits) is too large: no input needs a "
            f"number above {float(MAX_INTEGER):.3g}", node.start_mark)
    return -number if value.startswith("-") else number


def _construct_float(loader: Any, node: yaml.ScalarNode) -> float:
    value = loader.construct_scalar(node).lower()
    if value.endswith(".inf"):
        return float("-inf") if value.startswith("-") else float("inf")
    if value == ".nan":
        return float("nan")
    return float(value)


def _construct_mapping(loader: Any, node: yaml.MappingNode, deep: bool = False) -> dict:
    # keys written in this mapping must be unique; keys brought in by a merge (<<) may be
    # overridden by the mapping's own, as YAML's merge key defines
    seen: dict[Any, Any] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = loader.construct_object(key_node, deep=deep)
        try:
            duplicate = key in seen
        except TypeError:  # an unhashable key: the default constructor reports it
            break
        if duplicate:
            first = seen[key]
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first at line {first.line + 1})", key_node.start_mark)
        seen[key] = key_node.start_mark
    return loader.construct_mapping(node, deep=deep)


_Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _construct_float)
_Loader.add_constructor("tag:yaml.org,2002:map", _construct_mapping)


def _expanded_size(root: yaml.Node, bound: int) -> int:
    """The number of nodes of the document with every alias expanded, counted without
    expanding (a node reached twice counts its subtree twice); stops past ``bound``.
    A recursive alias (a node inside itself) is an error."""
    sizes: dict[int, int] = {}
    on_path: set[int] = set()
    # iterative post-order walk: deep documents must not hit Python's recursion limit
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        key = id(node)
        if children_done:
            on_path.discard(key)
            total = 1
            for child in _children(node):
                total += sizes[id(child)]
            sizes[key] = min(total, bound + 1)
            continue
        if key in sizes:
            continue
        if key in on_path:
            mark = node.start_mark
            raise _RecursiveAlias(mark)
        on_path.add(key)
        stack.append((node, True))
        for child in _children(node):
            if id(child) in on_path:
                raise _RecursiveAlias(child.start_mark)
            if id(child) not in sizes:
                stack.append((child, False))
    return sizes[id(root)]


class _RecursiveAlias(Exception):
    def __init__(self, mark: Any) -> None:
        self.mark = mark


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def load_yaml(path: str | os.PathLike[str], error: type[InputError] = InputError) -> Any:
    """Read (:func:`read_text`) and parse one YAML document; every failure is ``error``
    naming the file (and the line)."""
    text = read_text(path, error)
    return parse_yaml(text, path, error)


def parse_yaml(text: str, path: object = None, error: type[InputError] = InputError) -> Any:
    """Parse YAML text with the loader described in the module docstring."""
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        node_limit = limit("YAML nodes")
        try:
            size = _expanded_size(node, node_limit.value)
        except _RecursiveAlias as rec:
            raise error(f"invalid YAML: line {rec.mark.line + 1}, column {rec.mark.column + 1}: "
                        "an alias refers to a node it is inside (a recursive alias)", file=path) from None
        if size > node_limit.value:
            raise error(f"the document has more than {node_limit.value:,} nodes with its aliases expanded "
                        f"(the YAML nodes limit; {node_limit.how_to_raise()})", file=path)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        if mark is not None and problem.startswith("found character that"):
            # libyaml leaves the character out of the message: put it back
            lines = text.splitlines()
            line = lines[mark.line] if mark.line < len(lines) else ""
            char = line[mark.column] if mark.column < len(line) else ""
            problem = problem.replace("found character", f"found character {char!r}", 1)
            if char == "\t":
                problem += "; indent YAML with spaces, not tabs"
        context = getattr(exc, "context", None)
        msg = f"invalid YAML: {where}{problem}" + (f" ({context})" if context else "")
        raise error(msg, file=path) from None
    except RecursionError:
        raise error("invalid YAML: nested too deeply", file=path) from None
    finally:
        loader.dispose()


# -- output locations -------------------------------------------------------------------


_LOOP = "is a symbolic link loop (it leads back to itself): nothing can be written through it"


def _existing_ancestor(path: Path) -> Path:
    """The nearest part of ``path`` (itself included) that exists."""
    probe = path
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    return probe


def check_output_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check, before any work, that ``path`` is (or can be made) a writable folder.

    Refused: a file of that name, a path under a file, a folder (or the nearest existing
    parent) that cannot be written. Nothing is created here.
    """
    path = Path(path)
    if symlink_loop(path):
        raise InputError(_LOOP, file=path, key_path=option)
    if path.exists() and not path.is_dir():
        raise InputError("must be a directory, but a file of that name exists", file=path, key_path=option)
    _check_writable_folder(path, path, option)
    return path


def _check_writable_folder(folder: Path, named: Path, option: str) -> None:
    """``folder`` exists and can be written, or can be created: else an error naming ``named``."""
    probe = _existing_ancestor(folder)
    if not probe.is_dir():
        raise InputError(f"cannot be created: {probe} is a file, not a directory", file=named, key_path=option)
    which = "the folder" if probe == named else f"the folder {probe}"
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InputError(f"cannot be written: {which} is not writable", file=named, key_path=option)
    # os.access answers from permission bits, and as root it says yes to read-only mounts and
    # pseudo file systems (/proc, /sys): only writing a file there tells.
    try:
        fd, probe_file = tempfile.mkstemp(prefix=".bayesarb-probe-", dir=probe)
    except OSError as exc:
        raise InputError(f"cannot be written: {which} refuses new files ({exc.strerror})",
                         file=named, key_path=option) from None
    os.close(fd)
    os.unlink(probe_file)


def check_output_file(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Check, before any work, that a file can be written at ``path`` (its folder may be missing).

    Give the path as written: one ending in ``/`` names a folder (``Path`` would drop the slash
    and a file of the folder's name would be written)."""
    if os.fspath(path).endswith(("/", os.sep)):
        raise InputError("ends in '/', so it names a folder: give a file name", file=path, key_path=option)
    path = Path(path)
    if symlink_loop(path):
        raise InputError(_LOOP, file=path, key_path=option)
    if path.is_dir():
        raise InputError("must be a file name, but a directory of that name exists", file=path, key_path=option)
    if path.exists() and not path.is_file():
        raise InputError("is not a regular file", file=path, key_path=option)
    if path.exists() and not os.access(path, os.W_OK):
        raise InputError("cannot be written: the file is read-only", file=path, key_path=option)
    _check_writable_folder(path.parent, path, option)
    return path


# -- results folders ----------------------------------------------------------------------

#: the file whose presence marks a results folder as incomplete (a run was started and has
#: not finished: it is running, was interrupted or failed); see docs/limits.md
INCOMPLETE_MARKER = "INCOMPLETE"
#: the file a complete results folder always holds, written last
SUMMARY_FILE = "summary.json"


def mark_incomplete(folder: str | os.PathLike[str], reason: str = "a run started writing here") -> None:
    """Mark ``folder`` incomplete (write :data:`INCOMPLETE_MARKER`); call before writing any result."""
    atomic_write_text(Path(folder) / INCOMPLETE_MARKER, reason.rstrip("\n") + "\n")


def mark_complete(folder: str | os.PathLike[str]) -> None:
    """Remove the marker; call after :data:`SUMMARY_FILE` and every other result are in place."""
    (Path(folder) / INCOMPLETE_MARKER).unlink(missing_ok=True)


def results_incomplete(folder: str | os.PathLike[str]) -> str | None:
    """Why ``folder`` is not a complete results folder, or ``None`` when it is.

    A folder is complete when it holds :data:`SUMMARY_FILE` and no :data:`INCOMPLETE_MARKER`.
    """
    folder = Path(folder)
    marker = folder / INCOMPLETE_MARKER
    if marker.exists():
        try:
            note = marker.read_text(encoding="utf-8", errors="replace").strip()[:300]
        except OSError:
            note = ""
        return ("is marked incomplete (" + (note or "a run did not finish") + "); "
                f"finish the run, or delete {INCOMPLETE_MARKER} if you know the results are whole")
    if not (folder / SUMMARY_FILE).is_file():
        return f"holds no {SUMMARY_FILE}: the run that writes it did not finish (or this is not a results folder)"
    return None


# -- atomic writes --------------------------------------------------------------------------


_UMASK = os.umask(0)  # read once: umask can only be read by setting it
os.umask(_UMASK)


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and a rename: a crash never
    leaves a half-written file under the final name."""
    path = Path(path)
    if path.exists() and not path.is_file():  # the rename would replace a device, a FIFO or a socket
        raise InputError("is not a regular file: it is not replaced by a written file", file=path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            # mkstemp makes the file private (0600): give it the mode the file it replaces had,
            # or the one open() gives a new file, so results stay as readable as before
            os.fchmod(fh.fileno(), stat.S_IMODE(os.stat(path).st_mode) if path.exists() else 0o666 & ~_UMASK)
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_json(path: str | os.PathLike[str], data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=False) + "\n")


def atomic_write_jsonl(path: str | os.PathLike[str], rows: Iterable[Any]) -> None:
    atomic_write_text(path, "".join(json.dumps(r, separators=(",", ":")) + "\n" for r in rows))
