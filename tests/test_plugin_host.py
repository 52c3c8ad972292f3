"""The plugin host: entry-point discovery (faked, nothing installed), the environment
variables, broken and clashing plugins, did-you-mean, ``bayesarb plugins --json``."""

from __future__ import annotations

import json
from typing import Any

import pytest

import bayesarb
from bayesarb import plugins as plugins_mod
from bayesarb.cli import main
from bayesarb.errors import InputError, PluginError, UnknownNameError
from bayesarb.plugins import ENV_ALLOW, ENV_DISABLE_AUTOLOAD, PluginHost, get_host, reset_host


class FakeDist:
    def __init__(self, name: str) -> None:
        self.name = name


class FakeEntryPoint:
    """Stands in for ``importlib.metadata.EntryPoint``: a name, a distribution, load()."""

    def __init__(self, name: str, target: Any, dist: str = "fake-dist") -> None:
        self.name = name
        self.dist = FakeDist(dist)
        self._target = target
        self.loaded = False

    def load(self) -> Any:
        self.loaded = True
        if isinstance(self._target, BaseException):
            raise self._target
        return self._target


class EnginePlugin:
    def __init__(self, *names: str) -> None:
        self.names = names

    @bayesarb.hookimpl
    def bayesarb_register_engines(self, register):
        for n in self.names:
            register(n, lambda model, **kw: None, exact=False)


class WorldPlugin:
    @bayesarb.hookimpl
    def bayesarb_register_worlds(self, register):
        register("flatland", lambda scenario: None)


class MisspelledHook:
    @bayesarb.hookimpl
    def bayesarb_register_engine(self, register):  # missing "s": no such hook
        register("never", lambda model: None)


class RaisingPlugin:
    @bayesarb.hookimpl
    def bayesarb_register_worlds(self, register):
        raise RuntimeError("boom")


@pytest.fixture
def fake_entry_points(monkeypatch):
    """Replace entry-point discovery by a list the test controls."""
    monkeypatch.delenv(ENV_DISABLE_AUTOLOAD, raising=False)
    monkeypatch.delenv(ENV_ALLOW, raising=False)
    class EntryPoints(list):
        calls: list[str]

    eps = EntryPoints()
    calls: list[str] = []

    def entry_points(group: str):
        calls.append(group)
        return list(eps)

    monkeypatch.setattr(plugins_mod.importlib_metadata, "entry_points", entry_points)
    eps.calls = calls
    return eps


@pytest.fixture
def restore_host():
    yield
    reset_host(None)


def test_discovers_entry_points_and_records_origin(fake_entry_points):
    fake_entry_points += [FakeEntryPoint("engines", EnginePlugin("fast", "slow"), "engines-dist"),
                          FakeEntryPoint("worlds", WorldPlugin())]
    host = PluginHost()
    assert fake_entry_points.calls == ["bayesarb"]
    assert host.names("engine") == ["fast", "slow"]
    item = host.get("engine", "fast")
    assert (item.plugin, item.distribution, item.metadata) == ("engines", "engines-dist", {"exact": False})
    assert host.get("world", "flatland").plugin == "worlds"
    assert host.problems == []


def test_disable_autoload(fake_entry_points, monkeypatch):
    fake_entry_points.append(FakeEntryPoint("engines", EnginePlugin("fast")))
    monkeypatch.setenv(ENV_DISABLE_AUTOLOAD, "1")
    host = PluginHost()
    assert fake_entry_points.calls == [] and host.all_items() == []
    host.register_plugin(EnginePlugin("manual"), "manual")  # code registration still works
    assert host.names("engine") == ["manual"]
    monkeypatch.setenv(ENV_DISABLE_AUTOLOAD, "0")
    assert PluginHost().names("engine") == ["fast"]


@pytest.mark.parametrize("value, autoload", [("false", True), ("No", True), ("off", True), (" ", True),
                                             ("TRUE", False), ("yes", False), ("maybe", None)])
def test_disable_autoload_reads_the_words_of_a_switch(value, autoload, fake_entry_points, monkeypatch):
    # 'false' (any value but 0) used to switch autoload off
    fake_entry_points.append(FakeEntryPoint("engines", EnginePlugin("fast")))
    monkeypatch.setenv(ENV_DISABLE_AUTOLOAD, value)
    if autoload is None:
        with pytest.raises(InputError, match=f"{ENV_DISABLE_AUTOLOAD}: must be 1 or 0 .*got 'maybe'"):
            PluginHost()
    else:
        assert PluginHost().names("engine") == (["fast"] if autoload else [])


def test_allow_list(fake_entry_points, monkeypatch):
    a = FakeEntryPoint("engines", EnginePlugin("fast"))
    b = FakeEntryPoint("worlds", WorldPlugin())
    fake_entry_points += [a, b]
    monkeypatch.setenv(ENV_ALLOW, " worlds , other")
    host = PluginHost()
    assert host.names("world") == ["flatland"] and host.names("engine") == []
    assert not a.loaded  # not even imported
    # a name that is no installed plugin (a typo) loaded nothing without a word: now a problem
    assert [(p.plugin, p.message) for p in host.problems] == [
        (ENV_ALLOW, "the allow-list names 'other', which is no installed plugin; installed: engines, worlds")]


def test_failing_import_is_reported_by_name_and_the_rest_load(fake_entry_points):
    fake_entry_points += [FakeEntryPoint("broken", ImportError("No module named 'nothere'")),
                          FakeEntryPoint("worlds", WorldPlugin())]
    host = PluginHost()
    assert host.names("world") == ["flatland"]
    assert [p.plugin for p in host.problems] == ["broken"]
    assert "failed to import: ImportError: No module named 'nothere'" in host.problems[0].message
    with pytest.raises(PluginError, match="plugin 'broken'"):
        host.raise_problems()


def test_clashing_name_is_refused_and_reported(fake_entry_points):
    fake_entry_points += [FakeEntryPoint("a-first", EnginePlugin("same")),
                          FakeEntryPoint("b-second", EnginePlugin("same", "other"))]
    host = PluginHost()
    assert host.get("engine", "same").plugin == "a-first"
    assert host.get("engine", "other").plugin == "b-second"
    (problem,) = host.problems
    assert problem.plugin == "b-second"
    assert "engine 'same' is already registered by plugin 'a-first'" in problem.message


def test_typo_gets_did_you_mean(fake_entry_points):
    fake_entry_points.append(FakeEntryPoint("engines", EnginePlugin("pomegranate", "exact")))
    host = PluginHost()
    with pytest.raises(UnknownNameError, match=r"unknown engine 'exakt' \(did you mean 'exact'\?\); known: exact, pomegranate"):
        host.get("engine", "exakt")


def test_misspelled_hook_and_raising_hook_are_reported(fake_entry_points):
    fake_entry_points += [FakeEntryPoint("typo", MisspelledHook()),
                          FakeEntryPoint("raises", RaisingPlugin()),
                          FakeEntryPoint("worlds", WorldPlugin())]
    host = PluginHost()
    by_plugin = {p.plugin: p.message for p in host.problems}
    assert "bayesarb_register_engine" in by_plugin["typo"]
    assert "invalid plugin" in by_plugin["typo"]
    assert "bayesarb_register_worlds raised RuntimeError: boom" in by_plugin["raises"]
    assert host.names("world") == ["flatland"] and host.names("engine") == []


def test_invalid_item_names_and_factories(fake_entry_points):
    class Bad:
        @bayesarb.hookimpl
        def bayesarb_register_engines(self, register):
            register("Bad Name", lambda m: None)
            register("fine", "not callable")

    fake_entry_points.append(FakeEntryPoint("bad", Bad()))
    host = PluginHost()
    messages = [p.message for p in host.problems]
    assert any("invalid engine name 'Bad Name'" in m for m in messages)
    assert any("engine 'fine': factory is not callable" in m for m in messages)


def test_plugins_json_lists_kind_name_plugin_distribution(fake_entry_points, capsys, restore_host):
    fake_entry_points += [FakeEntryPoint("engines", EnginePlugin("fast"), "engines-dist"),
                          FakeEntryPoint("broken", ImportError("nope"))]
    reset_host(PluginHost())
    assert main(["plugins", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert {"kind": "engine", "name": "fast", "plugin": "engines", "distribution": "engines-dist",
            "exact": False} in doc["items"]
    assert doc["problems"][0]["plugin"] == "broken"
    assert main(["plugins"]) == 0
    out = capsys.readouterr().out
    assert "engine" in out and "fast" in out and "engines-dist" in out and "problem: plugin 'broken'" in out


def test_unregister_removes_items(fake_entry_points):
    fake_entry_points.append(FakeEntryPoint("engines", EnginePlugin("fast")))
    host = PluginHost()
    host.unregister_plugin("engines")
    assert host.names("engine") == []


def test_real_built_in_plugins_register_through_entry_points(monkeypatch, restore_host):
    monkeypatch.delenv(ENV_DISABLE_AUTOLOAD, raising=False)
    monkeypatch.setenv(ENV_ALLOW, "exact")
    reset_host(None)
    host = get_host()
    item = host.get("engine", "exact")
    assert item.plugin == "exact" and item.distribution == "bayesarb"
    assert item.metadata["exact"] is True
    assert get_host() is host
