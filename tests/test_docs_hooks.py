"""Every hook is documented in docs/plugins.md and really reaches the host: a plugin
implementing it alone registers its kind, and a shipped plugin uses it (after datasette's
``test_docs.py`` / ``test_plugins.py``): cheap checks that keep hooks and docs together."""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path
from typing import Any

import pytest

import bayesarb
from bayesarb import cli, hookspecs
from bayesarb.plugins import KINDS, PluginHost, reset_host

ROOT = Path(__file__).resolve().parent.parent
DOC = (ROOT / "docs" / "plugins.md").read_text(encoding="utf-8")


def hook_names() -> list[str]:
    names = [n for n, f in inspect.getmembers(hookspecs, inspect.isfunction)
             if hasattr(f, "bayesarb_spec")]  # pluggy marks hookspecs with "<project>_spec"
    assert names, "no hookspecs found"
    return sorted(names)


def test_every_hook_has_a_kind() -> None:
    assert set(hook_names()) == set(KINDS)


@pytest.mark.parametrize("hook", hook_names())
def test_hook_is_documented(hook: str) -> None:
    heading = re.search(rf"^### `{hook}\(register\)`$", DOC, re.MULTILINE)
    assert heading, f"docs/plugins.md has no '### `{hook}(register)`' entry"
    section = DOC[heading.end():].split("\n### ", 1)[0].split("\n## ", 1)[0]
    for label in ("*Signature:*", "*When:*", "*What it must do:*", "*Factory:*"):
        assert label in section, f"the entry for {hook} lacks {label}"
    signature = next(h["signature"] for h in hookspecs.hook_reference() if h["hook"] == hook)
    assert signature in section  # the typed register protocol, as `bayesarb plugins --hooks` prints it
    assert "factory(" in section


@pytest.mark.parametrize("hook", hook_names())
def test_hook_registers_its_kind_and_nothing_else(hook: str) -> None:
    # a plugin implementing this one hook: its item reaches the host under the hook's kind
    kind = KINDS[hook]

    def implementation(self: Any, register: Any) -> None:
        register(f"only-{kind}", object, description="registered through " + hook)

    plugin = type("OnlyThisHook", (), {hook: bayesarb.hookimpl(implementation)})()
    host = PluginHost(autoload=False)
    host.register_plugin(plugin, "only-plugin")
    assert host.problems == []
    item = host.get(kind, f"only-{kind}")
    assert item.plugin == "only-plugin" and item.factory is object
    assert all(f"only-{kind}" not in host.names(other) for other in KINDS.values() if other != kind)


@pytest.mark.parametrize("hook", hook_names())
def test_hook_is_used_by_a_shipped_plugin(hook: str) -> None:
    # the installed host calls every hook: some shipped plugin registers an item through it
    host = PluginHost()
    kind = KINDS[hook]
    assert host.names(kind), f"no installed plugin registers a {kind} through {hook}"
    assert all(host.get(kind, name).plugin for name in host.names(kind))


class EveryHook:
    """One throwaway item per hook."""

    @bayesarb.hookimpl
    def bayesarb_register_worlds(self, register: Any) -> None:
        register("doc-world", object, description="w")

    @bayesarb.hookimpl
    def bayesarb_register_sensors(self, register: Any) -> None:
        register("doc-sensor", object, size=3)

    @bayesarb.hookimpl
    def bayesarb_register_engines(self, register: Any) -> None:
        register("doc-engine", object, exact=False)

    @bayesarb.hookimpl
    def bayesarb_register_dynamics(self, register: Any) -> None:
        register("doc-dynamics", object)

    @bayesarb.hookimpl
    def bayesarb_register_behaviors(self, register: Any) -> None:
        register("doc-behavior", object)

    @bayesarb.hookimpl
    def bayesarb_register_perceptions(self, register: Any) -> None:
        register("doc-perception", object)

    @bayesarb.hookimpl
    def bayesarb_register_motions(self, register: Any) -> None:
        register("doc-motion", object)

    @bayesarb.hookimpl
    def bayesarb_register_arms(self, register: Any) -> None:
        register("doc-arm", object)


def test_every_hook_registers_through_the_host_and_shows_in_plugins(capsys: pytest.CaptureFixture[str]) -> None:
    assert {n for n in dir(EveryHook) if n.startswith("bayesarb_")} == set(hook_names())
    host = PluginHost(autoload=False)
    host.register_plugin(EveryHook(), "doc-plugin", distribution="doc-dist")
    assert host.problems == []
    reset_host(host)
    try:
        assert cli.main(["plugins", "--json"]) == 0
    finally:
        reset_host(None)
    listed = {(i["kind"], i["name"]): i for i in json.loads(capsys.readouterr().out)["items"]}
    for kind in KINDS.values():
        item = listed[(kind, f"doc-{kind}")]
        assert item["plugin"] == "doc-plugin" and item["distribution"] == "doc-dist"
    assert listed[("engine", "doc-engine")]["exact"] is False


def test_a_misspelt_hook_is_a_problem_named_by_plugin() -> None:
    class Typo:
        @bayesarb.hookimpl
        def bayesarb_register_behavior(self, register: Any) -> None:  # missing "s"
            register("x", object)

    host = PluginHost(autoload=False)
    host.register_plugin(Typo(), "typo-plugin")
    assert [p.plugin for p in host.problems] == ["typo-plugin"]
    assert "bayesarb_register_behavior" in host.problems[0].message


def test_the_troubleshooting_section_names_every_switch() -> None:
    section = DOC.split("## What to do when a plugin breaks", 1)[1]
    for switch in ("BAYESARB_DISABLE_PLUGIN_AUTOLOAD", "BAYESARB_PLUGINS", "BAYESARB_DEBUG=1", "bayesarb plugins"):
        assert switch in section


def test_bayesarb_testing_exports_the_three_checkers() -> None:
    import bayesarb.testing as testing

    for name in ("check_world", "check_engine", "check_behavior_network"):
        assert name in testing.__all__
        assert callable(getattr(testing, name))
