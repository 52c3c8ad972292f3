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

import difflib
import importlib.metadata as importlib_metadata
import inspect
import os
import re
import threading
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import pluggy

from . import hookspecs
from .errors import InputError, PluginError, UnknownNameError, did_you_mean
from .limits import env_switch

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

    def option_names(self, *consumed: str) -> list[str] | None:
        """The keyword options the factory accepts (``None``: any, it takes ``**kwargs``),
        without the ``consumed`` ones the host passes itself."""
        try:
            params = inspect.signature(self.factory).parameters.values()
        except (TypeError, ValueError):  # a builtin or C callable without a signature
            return None
        if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
            return None
        return [p.name for p in params
                if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY) and p.name not in consumed]

    def accepts(self, keyword: str) -> bool:
        """Whether the factory has a parameter named ``keyword`` (the host passes some
        context, such as itself, only to factories that ask for it)."""
        try:
            params = inspect.signature(self.factory).parameters
        except (TypeError, ValueError):
            return False
        p = params.get(keyword)
        return p is not None and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)

    def build(self, *args: Any, options: Mapping[str, Any] | None = None, file: object | None = None,
              key_path: str = "", fixed: Mapping[str, Any] | None = None) -> Any:
        """Call the factory with ``args``, the host's own keywords ``fixed`` and the user's
        ``options`` (from the file ``file`` at ``key_path``).

        An option the factory does not accept is an :class:`~bayesarb.errors.UnknownNameError`
        at ``key_path.OPTION`` with "did you mean"; a ``TypeError`` or ``ValueError`` the
        factory raises while user options are given becomes an
        :class:`~bayesarb.errors.InputError` at ``key_path`` (bad input, exit 2), never an
        internal error.
        """
        options = dict(options or {})
        fixed = dict(fixed or {})
        what = f"{self.kind} '{self.name}'"
        accepted = self.option_names(*fixed)
        if accepted is not None:
            n_positional = len(args)
            settable = accepted[n_positional:] if n_positional else accepted
            for key in options:
                if key not in settable:
                    raise UnknownNameError(f"{what} option", str(key), settable, file=file,
                                           key_path=f"{key_path}.{key}" if key_path else str(key))
        try:
            return self.factory(*args, **fixed, **options)
        except InputError as exc:
            if exc.file or not options:
                raise
            # the plugin checked its own options but could not know where they came from
            name = getattr(exc, "name", None)
            inner = exc.key_path[len("options."):] if exc.key_path.startswith("options.") else exc.key_path
            if isinstance(name, str) and name in options:
                where = f"{key_path}.{name}"
            elif inner and inner.split(".")[0].split("[")[0] in options:
                where = f"{key_path}.{inner}"
            else:
                where = key_path
            raise InputError(exc.problem, file=file, key_path=where) from None
        except (TypeError, ValueError) as exc:
            if not options:
                raise  # no user options: a bug in the plugin, reported as one
            raise InputError(f"{what}: {exc}", file=file, key_path=key_path) from None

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
            autoload = not env_switch(ENV_DISABLE_AUTOLOAD)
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
        entry_points = sorted(entry_points, key=lambda e: e.name)
        installed = [ep.name for ep in entry_points]
        for name in sorted(set(self.allow or ()) - set(installed)):  # a typo would load nothing silently
            self.problems.append(PluginProblem(
                ENV_ALLOW, f"the allow-list names '{name}', which is no installed plugin"
                f"{did_you_mean(name, installed)}; installed: {', '.join(installed) or 'none'}"))
        for ep in entry_points:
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
        """Register a plugin object (a module or an instance with hook implementations).

        A function whose name starts with ``bayesarb_`` but is no hook (a misspelt hook)
        makes the plugin invalid, with "did you mean" naming the closest hook.
        """
        misspelt = _misspelt_hooks(plugin)
        if misspelt:
            self.problems.append(PluginProblem(name, "invalid plugin: " + "; ".join(misspelt)))
            return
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


def _misspelt_hooks(plugin: object) -> list[str]:
    """One message per attribute named like a hook (``bayesarb_...``) that is not one."""
    hooks = list(KINDS)
    out = []
    for attr in sorted(dir(plugin)):
        if not attr.startswith(hookspecs.PROJECT + "_") or attr in hooks:
            continue
        value = getattr(plugin, attr, None)
        if not (inspect.isfunction(value) or inspect.ismethod(value)):
            continue
        # pluggy reads only functions marked @hookimpl; a bayesarb_register_* function without
        # the marker is a hook that was meant but would be ignored without a word
        if not (hasattr(value, hookspecs.PROJECT + "_impl") or attr.startswith(hookspecs.PROJECT + "_register")):
            continue
        close = difflib.get_close_matches(attr, hooks, n=1, cutoff=0.6)  # one hook: the closest
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        out.append(f"'{attr}' is not a bayesarb hook{hint}; hooks: bayesarb plugins --hooks")
    return out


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
