"""The plugin host: discovers plugins through the ``bayesarb`` entry-point group and
keeps the registry of every item they register.

Environment variables (read when a host is created):

``BAYESARB_DISABLE_PLUGIN_AUTOLOAD``
    Any non-empty value other than ``0`` skips entry-point discovery entirely; only
    plugins registered in code (:meth:`PluginHost.register_plugin`) are used.
``BAYESARB_PLUGINS``
    A comma-separated allow-list of entry-point names (``exact,kinematic``); only
    those are loaded.
"""

from __future__ import annotations

import importlib.metadata as importlib_metadata
import os
import re
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import pluggy

from . import hookspecs
from .errors import PluginError, UnknownNameError

__all__ = [
    "ENV_DISABLE_AUTOLOAD",
    "ENV_ALLOW",
    "KINDS",
    "RegisteredItem",
    "PluginProblem",
    "PluginHost",
    "get_host",
    "reset_host",
]

ENV_DISABLE_AUTOLOAD = "BAYESARB_DISABLE_PLUGIN_AUTOLOAD"
ENV_ALLOW = "BAYESARB_PLUGINS"
ENTRY_POINT_GROUP = "bayesarb"
KINDS: dict[str, str] = hookspecs.hook_kinds()
_NAME_RE = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")


@dataclass(frozen=True)
class RegisteredItem:
    """One registered item and where it came from."""

    kind: str
    name: str
    factory: Callable[..., Any]
    plugin: str
    distribution: str | None
    metadata: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "kind": self.kind,
            "name": self.name,
            "plugin": self.plugin,
            "distribution": self.distribution,
            **{k: v for k, v in self.metadata.items() if isinstance(v, (str, int, float, bool))},
        }


@dataclass(frozen=True)
class PluginProblem:
    """A plugin that failed to import, or an item it could not register."""

    plugin: str
    message: str


class PluginHost:
    """Loads plugins and holds the registry.

    ``autoload=None`` follows :data:`ENV_DISABLE_AUTOLOAD`; ``allow=None`` follows
    :data:`ENV_ALLOW`.
    """

    def __init__(self, autoload: bool | None = None, allow: Iterable[str] | None = None) -> None:
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.items: dict[str, dict[str, RegisteredItem]] = {kind: {} for kind in KINDS.values()}
        self.problems: list[PluginProblem] = []
        self._distributions: dict[str, str | None] = {}
        self._collected: set[str] = set()
        if autoload is None:
            autoload = os.environ.get(ENV_DISABLE_AUTOLOAD, "") in ("", "0")
        if allow is None:
            raw = os.environ.get(ENV_ALLOW, "").strip()
            allow = [a.strip() for a in raw.split(",") if a.strip()] if raw else None
        self.allow = None if allow is None else set(allow)
        if autoload:
            self.load_entrypoints()

    # -- loading -------------------------------------------------------------------
    def load_entrypoints(self, entry_points: Iterable[Any] | None = None) -> None:
        """Import every plugin of the entry-point group (or the given entry points)."""
        if entry_points is None:
            entry_points = importlib_metadata.entry_points(group=ENTRY_POINT_GROUP)
        for ep in sorted(entry_points, key=lambda e: e.name):
            if self.allow is not None and ep.name not in self.allow:
                continue
            if self.pm.has_plugin(ep.name):
                continue
            dist = getattr(getattr(ep, "dist", None), "name", None)
            try:
                plugin = ep.load()
            except Exception as exc:  # a broken plugin must not take the others down
                self.problems.append(
                    PluginProblem(ep.name, f"failed to import: {type(exc).__name__}: {exc}")
                )
                continue
            self.register_plugin(plugin, ep.name, distribution=dist)

    def register_plugin(self, plugin: object, name: str, distribution: str | None = None) -> None:
        """Register a plugin object (a module or an instance with hook implementations)."""
        try:
            self.pm.register(plugin, name=name)
            self.pm.check_pending()
        except Exception as exc:  # pluggy's PluginValidationError and ValueError
            if self.pm.has_plugin(name):
                self.pm.unregister(name=name)
            self.problems.append(PluginProblem(name, f"invalid plugin: {exc}"))
            return
        self._distributions[name] = distribution
        self._collect(name)

    def unregister_plugin(self, name: str) -> None:
        """Remove a plugin and every item it registered."""
        if self.pm.has_plugin(name):
            self.pm.unregister(name=name)
        for registry in self.items.values():
            for key in [k for k, item in registry.items() if item.plugin == name]:
                del registry[key]
        self._collected.discard(name)

    def _collect(self, plugin_name: str) -> None:
        plugin = self.pm.get_plugin(plugin_name)
        for hook_name, kind in KINDS.items():
            hook = getattr(self.pm.hook, hook_name)
            for impl in hook.get_hookimpls():
                if impl.plugin is not plugin:
                    continue
                register = self._make_register(kind, plugin_name)
                try:
                    impl.function(register=register)
                except Exception as exc:  # report by plugin name, keep the rest
                    self.problems.append(
                        PluginProblem(plugin_name, f"{hook_name} raised {type(exc).__name__}: {exc}")
                    )
        self._collected.add(plugin_name)

    def _make_register(self, kind: str, plugin_name: str) -> Callable[..., None]:
        def register(name: str, factory: Callable[..., Any], **metadata: Any) -> None:
            if not isinstance(name, str) or not _NAME_RE.match(name):
                self.problems.append(PluginProblem(plugin_name, f"invalid {kind} name {name!r}"))
                return
            if not callable(factory):
                self.problems.append(
                    PluginProblem(plugin_name, f"{kind} '{name}': factory is not callable")
                )
                return
            existing = self.items[kind].get(name)
            if existing is not None:
                self.problems.append(
                    PluginProblem(
                        plugin_name,
                        f"{kind} '{name}' is already registered by plugin '{existing.plugin}'; "
                        "this one is ignored",
                    )
                )
                return
            self.items[kind][name] = RegisteredItem(
                kind, name, factory, plugin_name, self._distributions.get(plugin_name), dict(metadata)
            )

        return register

    # -- lookup --------------------------------------------------------------------
    def names(self, kind: str) -> list[str]:
        return sorted(self.items[kind])

    def get(self, kind: str, name: str, **where: Any) -> RegisteredItem:
        """The item of ``kind`` called ``name``; a typo gets "did you mean"."""
        if kind not in self.items:
            raise ValueError(f"unknown item kind {kind!r}")
        try:
            return self.items[kind][name]
        except KeyError:
            raise UnknownNameError(kind, str(name), self.items[kind], **where) from None

    def create(self, kind: str, name: str, *args: Any, **kwargs: Any) -> Any:
        return self.get(kind, name).factory(*args, **kwargs)

    def all_items(self) -> list[RegisteredItem]:
        return [item for kind in self.items for item in sorted(self.items[kind].values(), key=lambda i: i.name)]

    def raise_problems(self) -> None:
        """Raise a :class:`PluginError` summarising every recorded problem, if any."""
        if self.problems:
            raise PluginError("; ".join(f"plugin '{p.plugin}': {p.message}" for p in self.problems))


_HOST: PluginHost | None = None
_LOCK = threading.Lock()


def get_host() -> PluginHost:
    """The process-wide plugin host, created (and plugins loaded) on first use."""
    global _HOST
    with _LOCK:
        if _HOST is None:
            _HOST = PluginHost()
        return _HOST


def reset_host(host: PluginHost | None = None) -> None:
    """Replace (or forget) the process-wide host; tests use this."""
    global _HOST
    with _LOCK:
        _HOST = host
