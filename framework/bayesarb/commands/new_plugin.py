"""``bayesarb new-plugin NAME --kind KIND [--dir DIR] [--force]``: write a plugin package.

The package (``bayesarb-NAME``, module ``bayesarb_NAME``) is ready to install and test::

    bayesarb-NAME/
      pyproject.toml                    the entry point, the test extra, pytest settings
      README.md
      src/bayesarb_NAME/__init__.py     the hook implementation
      src/bayesarb_NAME/KIND.py         the item: start changing it here
      src/bayesarb_NAME/py.typed
      src/bayesarb_NAME/models/         (behavior) networks extending the paper's
      tests/test_bayesarb_NAME.py       registration and the bayesarb.testing check
      scenarios/NAME.yaml               a regression scenario with an expect: block

``pip install -e "bayesarb-NAME[test]"`` then ``python -m pytest`` in it passes at once.
The templates ship inside the bayesarb package (``bayesarb/templates/plugin``).
"""

from __future__ import annotations

import argparse
import importlib.resources
import re
import sys
from pathlib import Path
from string import Template
from typing import TYPE_CHECKING, Any

from ..errors import InputError, UnknownNameError

if TYPE_CHECKING:
    if sys.version_info >= (3, 11):
        from importlib.resources.abc import Traversable
    else:
        from importlib.abc import Traversable

__all__ = ["run", "KINDS", "write_plugin"]

#: kind -> (hook, the bayesarb.testing check its test runs, what the registered factory is)
KINDS: dict[str, dict[str, str]] = {
    "behavior": {"hook": "bayesarb_register_behaviors", "check": "check_behavior", "factory": "${Class}",
                 "description": "a behavior that drives straight, ramping up after each start"},
    "sensor": {"hook": "bayesarb_register_sensors", "check": "check_sensor", "factory": "${Class}",
               "description": "a forward-looking range finder"},
    "engine": {"hook": "bayesarb_register_engines", "check": "check_engine", "factory": "${Class}Engine",
               "description": "exact inference by variable elimination (numpy.einsum)"},
    "world": {"hook": "bayesarb_register_worlds", "check": "check_world", "factory": "${Class}World",
              "description": "the kinematic world with wheel slip"},
    "perception": {"hook": "bayesarb_register_perceptions", "check": "check_perception",
                   "factory": "${Class}Perception",
                   "description": "the khepera perception plus a light_ahead proposition"},
    "motion": {"hook": "bayesarb_register_motions", "check": "check_motion", "factory": "${Class}",
               "description": "a moving obstacle that drives in circles"},
    "arm": {"hook": "bayesarb_register_arms", "check": "an episode run twice", "factory": "make_${ident}",
            "description": "the proposed arm with the Bayesian bias at half strength"},
}
# a distribution name (bayesarb-NAME) must end in a letter or digit, or pip refuses it
_NAME = re.compile(r"^[a-z](?:[a-z0-9_\-]{0,62}[a-z0-9])?$")  # at most 64: it names a folder and a module
_TEMPLATES = ("templates", "plugin")


def _entry(*parts: str) -> Traversable:
    # one part per joinpath: Python 3.10's Traversable.joinpath takes a single name
    entry = importlib.resources.files("bayesarb")
    for part in (*_TEMPLATES, *parts):
        entry = entry.joinpath(part)
    return entry


def _template(*parts: str) -> str:
    return _entry(*parts).read_text(encoding="utf-8")


def _has(*parts: str) -> bool:
    return _entry(*parts).is_file()


def _values(name: str, kind: str) -> dict[str, str]:
    from .. import __version__

    ident = name.replace("-", "_")
    values = {
        "name": name,
        "ident": ident,
        "Class": "".join(part.capitalize() for part in re.split(r"[_\-]", name) if part),
        "module": f"bayesarb_{ident}",
        "project": f"bayesarb-{name.replace('_', '-')}",
        "plugin": ident,
        "kind": kind,
        "hook": KINDS[kind]["hook"],
        "check": KINDS[kind]["check"],
        "description": KINDS[kind]["description"],
        "bayesarb_version": ".".join(__version__.split(".")[:2]),
    }
    values["factory"] = Template(KINDS[kind]["factory"]).substitute(values)
    return values


def write_plugin(name: str, kind: str, target: Path, force: bool = False) -> list[Path]:
    """Write the package for ``name`` of ``kind`` into ``target``; return the files written."""
    if kind not in KINDS:
        raise UnknownNameError("plugin kind", kind, KINDS, key_path="--kind")
    if not _NAME.match(name):
        raise InputError(f"the name must be at most 64 lowercase letters, digits, '-' and '_', starting with a "
                         f"letter and ending with a letter or digit, got {name!r}", key_path="NAME")
    if name.startswith("bayesarb"):
        raise InputError(f"give the plugin's own name ('wait'), not the package's ({name!r}): the package "
                         "becomes bayesarb-NAME", key_path="NAME")
    from ..hookspecs import hook_kinds

    if KINDS[kind]["hook"] not in hook_kinds():
        raise InputError(f"this bayesarb has no hook {KINDS[kind]['hook']} for the kind '{kind}'",
                         key_path="--kind")
    if target.exists() and not target.is_dir():
        raise InputError("exists and is not a folder", file=target)
    if target.is_dir() and any(target.iterdir()) and not force:
        raise InputError("the folder exists and is not empty (use --force to write into it)", file=target)
    v = _values(name, kind)
    fill = lambda text: Template(text).substitute(v)  # noqa: E731 - a one-line helper
    extra = ""
    if _has(kind, "models", "bn.yaml.tmpl"):
        extra = (f"- `src/{v['module']}/models/` -- the networks the scenario uses, each extending the paper's "
                 f"(`extends: bayesarb:paper_bn`); name them `{v['module']}:{name}_bn`.\n")
    v["extra_files"] = extra
    test_parts = {"test_imports": fill(_template(kind, "test_imports.tmpl")),
                  "test_body": fill(_template(kind, "test_body.tmpl")).rstrip() + "\n"}
    files: dict[str, str] = {
        "pyproject.toml": fill(_template("common", "pyproject.toml.tmpl")),
        "README.md": fill(_template("common", "README.md.tmpl")),
        f"src/{v['module']}/__init__.py": fill(_template(kind, "init.py.tmpl")),
        f"src/{v['module']}/{kind}.py": fill(_template(kind, "item.py.tmpl")),
        f"src/{v['module']}/py.typed": "",
        f"tests/test_{v['module']}.py": Template(_template("common", "test_conformance.py.tmpl")).substitute(
            {**v, **test_parts}).rstrip() + "\n",
        f"scenarios/{name}.yaml": fill(_template(kind, "scenario.yaml.tmpl")),
    }
    for model in ("bn", "bayes"):
        if _has(kind, "models", f"{model}.yaml.tmpl"):
            files[f"src/{v['module']}/models/{name}_{model}.yaml"] = fill(_template(kind, "models", f"{model}.yaml.tmpl"))
    written = []
    for rel, text in files.items():
        path = target / rel
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        except OSError as exc:
            raise InputError(f"cannot write: {exc.strerror or exc}", file=path) from None
        written.append(path)
    return written


def _registered(kind: str, name: str) -> str | None:
    """What already registers the item ``name`` of ``kind`` among the installed plugins."""
    from ..plugins import get_host

    item = get_host().items.get(kind, {}).get(name)
    if item is None:
        return None
    return f"{kind} '{name}' is already registered by plugin '{item.plugin}' ({item.distribution or 'no distribution'})"


def run(args: argparse.Namespace) -> int:
    target = Path(args.dir) if args.dir else Path.cwd() / f"bayesarb-{args.name.replace('_', '-')}"
    written = write_plugin(args.name, args.kind, target, force=args.force)
    clash = _registered(args.kind, args.name)
    if clash:
        print(f"bayesarb new-plugin: warning: NAME: {clash}; once both are installed, the one loaded second is "
              "ignored: rename the item before installing the package", file=sys.stderr)
    values: dict[str, Any] = _values(args.name, args.kind)
    print(f"wrote {len(written)} files for the {args.kind} plugin {values['project']} in {target}:")
    for path in written:
        print(f"  {path.relative_to(target)}")
    print("next:")
    print(f"  pip install -e \"{target}[test]\"")
    print(f"  cd {target} && python -m pytest")
    return 0
