"""Every hook is documented in docs/plugins.md and exercised by a test (after datasette's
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
TEST_DIRS = [ROOT / "tests", ROOT / "docs" / "examples" / "bayesarb-backoff" / "tests"]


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
    assert f"{hook}(register: Register) -> None" in section
    assert "factory(" in section


@pytest.mark.parametrize("hook", hook_names())
def test_hook_is_used_by_some_test(hook: str) -> None:
    me = Path(__file__).resolve()
    users = [p for d in TEST_DIRS if d.is_dir() for p in d.glob("test_*.py")
             if p.resolve() != me and hook in p.read_text(encoding="utf-8")]
    assert users, f"no test (besides this one) implements {hook}"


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
