"""``bayesarb draw``: PNG and DOT."""

from __future__ import annotations

import re
from pathlib import Path

import networkx as nx
import pytest

from bayesarb.behaviornet import load_behavior_network
from bayesarb.cli import main
from bayesarb.plugins import PluginHost, reset_host

EXAMPLE = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "khepera_bn.yaml"
EDGE = re.compile(r'^\s*"([^"]+)" -> "([^"]+)" \[kind=(\w+), proposition="([^"]+)"')


@pytest.fixture(autouse=True)
def only_maes_plugin():
    reset_host(PluginHost(allow=["maes"]))
    yield
    reset_host(None)


def parse_dot(text: str) -> nx.MultiDiGraph:
    """A small reader for the DOT this command writes (pydot is not a dependency)."""
    g = nx.MultiDiGraph()
    for line in text.splitlines():
        m = EDGE.match(line)
        if m:
            u, v, kind, j = m.groups()
            g.add_edge(u, v, kind=kind, proposition=j)
    return g


def test_dot_has_every_link(tmp_path, capsys):
    out = tmp_path / "net.dot"
    assert main(["draw", str(EXAMPLE), "--out", str(out)]) == 0
    text = out.read_text()
    assert text.startswith('digraph "khepera" {') and text.rstrip().endswith("}")
    assert text.count("{") == text.count("}")
    spec = load_behavior_network(EXAMPLE, behaviors=None)
    got = {(u, v, d["kind"], d["proposition"]) for u, v, d in parse_dot(text).edges(data=True)}
    for u, v, d in spec.links.edges(data=True):
        assert ("m:" + u, "m:" + v, d["kind"], d["proposition"]) in got
    for j, m in spec.links.sensor_links:
        assert ("p:" + j, "m:" + m, "sensor", j) in got
    for m, g in spec.links.goal_links:
        assert ("m:" + m, "p:" + g, "goal", g) in got
    internal = [e for e in got if e[2] in ("predecessor", "successor", "conflictor")]
    assert len(internal) == spec.links.number_of_edges()
    for m in spec.modules:
        assert f'"m:{m.name}" [shape=box' in text


def test_dot_with_state_fades_inactive_links(tmp_path):
    out = tmp_path / "net.dot"
    assert main(["draw", str(EXAMPLE), "--out", str(out), "--state", "nothing"]) == 0
    lines = out.read_text().splitlines()
    conflict = [ln for ln in lines if "kind=conflictor" in ln]
    assert conflict and all('color="#c0392b55"' in ln for ln in conflict)  # near_obstacle false
    forward = [ln for ln in lines if '"m:go_straight" -> "m:follow_light" [kind=successor' in ln]
    assert forward and '55"' not in forward[0]  # go_straight executable, near_light false: active
    assert '"m:go_straight" [shape=box, label="go_straight", style=filled' in out.read_text()


def test_png_is_written(tmp_path):
    out = tmp_path / "sub" / "net.png"
    assert main(["draw", str(EXAMPLE), "--out", str(out), "--state", "near_obstacle,shade_area"]) == 0
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert not list(out.parent.glob(".*tmp*"))


def test_bad_output_and_state(tmp_path, capsys):
    assert main(["draw", str(EXAMPLE), "--out", str(tmp_path / "net.svg")]) == 2
    assert "--out: the output must end in .png or .dot" in capsys.readouterr().err
    assert main(["draw", str(EXAMPLE), "--out", str(tmp_path / "n.dot"), "--state", "near_lihgt"]) == 2
    assert "did you mean 'near_light'" in capsys.readouterr().err
