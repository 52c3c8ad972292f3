"""Model files named as package resources: ``PACKAGE:NAME``.

A scenario, a network's ``extends:`` and every command that reads a network accept
either a path or a package resource. ``bayesarb:paper_bayes`` is the file
``models/paper_bayes.yaml`` inside the installed ``bayesarb`` package; a plugin ships its
own models the same way (``bayesarb_mine:my_bn`` is ``bayesarb_mine/models/my_bn.yaml``).
``NAME`` may carry its suffix and sub-folders (``bayesarb:models/paper_bn.yaml`` works
too); without a suffix ``.yaml`` is tried, then ``.yml``.

A reference is a resource only when the part before the colon is a dotted Python name
and the reference is not an existing path, so Windows paths (``C:\\models\\bn.yaml``)
and relative paths keep working.
"""

from __future__ import annotations

import importlib.resources
import importlib.util
import os
import re
from pathlib import Path

from .errors import InputError
from .limits import path_problem

__all__ = ["is_resource", "resolve_model_path", "MODELS_FOLDER"]

#: the folder inside a package where ``PACKAGE:NAME`` looks first
MODELS_FOLDER = "models"
# a dotted module name of at least two characters (so "C:" drive letters never match)
_RESOURCE = re.compile(r"^(?P<package>[A-Za-z_][A-Za-z0-9_]+(?:\.[A-Za-z_][A-Za-z0-9_]*)*):(?P<name>[^:]+)$")


def is_resource(ref: str | os.PathLike[str]) -> bool:
    """Whether ``ref`` is written as ``PACKAGE:NAME`` (and is not an existing path)."""
    text = os.fspath(ref)
    return bool(_RESOURCE.match(text)) and not Path(text).exists()


def _candidates(name: str) -> list[str]:
    stem = name.strip("/")
    names = [stem] if Path(stem).suffix else [stem + ".yaml", stem + ".yml", stem]
    return [f"{MODELS_FOLDER}/{n}" for n in names] + names


def resolve_model_path(ref: str | os.PathLike[str], base: str | os.PathLike[str] | None = None,
                       error: type[InputError] = InputError) -> Path:
    """The file ``ref`` names: a ``PACKAGE:NAME`` resource, or a path (relative to the
    folder ``base`` when given). Raises ``error`` for an unknown package or a resource
    that does not exist; a missing plain path is left to the loader to report."""
    text = os.fspath(ref)
    problem = path_problem(text)
    if problem:
        raise error(problem)
    match = _RESOURCE.match(text)
    if match is None or Path(text).exists():
        path = Path(text)
        return path if base is None or path.is_absolute() else Path(base) / path
    package, name = match.group("package"), match.group("name")
    try:
        found = importlib.util.find_spec(package)
    except (ImportError, ValueError):
        found = None
    if found is None:
        raise error(f"package resource '{text}': no installed package '{package}'")
    if found.submodule_search_locations is None:  # importlib.resources.files raised TypeError
        raise error(f"package resource '{text}': '{package}' is a module, not a package (models are files "
                    "inside a package)")
    root = importlib.resources.files(package)
    for candidate in _candidates(name):
        entry = root.joinpath(candidate)
        if entry.is_file():
            # installed packages are plain folders here (wheels and editable installs);
            # a zipped package has no file path, which the loaders need
            return Path(str(entry))
    available = sorted(
        p.name.rsplit(".", 1)[0] for p in (root / MODELS_FOLDER).iterdir() if p.name.endswith((".yaml", ".yml"))
    ) if (root / MODELS_FOLDER).is_dir() else []
    from .errors import did_you_mean

    hint = did_you_mean(name, available)
    known = ", ".join(f"{package}:{a}" for a in available) or "none"
    raise error(f"package resource '{text}': no model '{name}' in package '{package}'{hint}; known: {known}")
