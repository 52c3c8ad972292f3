"""``bayesarb infer`` on the shipped example networks, its errors, and a light start-up."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bayesarb.bayesnet import load_bayesnet
from bayesarb.cli import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "scenarios" / "examples"
SPRINKLER = EXAMPLES / "sprinkler.yaml"
ASIA = EXAMPLES / "asia.yaml"
PAPER = EXAMPLES / "avoid_moving_obstacles.yaml"
HEAVY = ("torch", "pomegranate", "pybullet", "matplotlib")


def enumerate_posteriors(path: Path, hard: dict, soft: dict) -> dict[str, np.ndarray]:
    """Brute force: every full assignment, chain rule, evidence weights (itertools only)."""
    import itertools

    model = load_bayesnet(path)
    nodes = model.nodes
    totals = {n.name: np.zeros(n.cardinality) for n in nodes}
    for assignment in itertools.product(*(range(n.cardinality) for n in nodes)):
        value = dict(zip(model.node_names, assignment))
        w = model.joint_probability(value)
        for name, state in hard.items():
            w *= float(model.node(name).states[value[name]] == state)
        for name, vec in soft.items():
            w *= vec[value[name]]
        for n in nodes:
            totals[n.name][value[n.name]] += w
    return {k: v / v.sum() for k, v in totals.items()}


def run_json(capsys, *argv: str) -> dict:
    assert main(["infer", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_sprinkler_matches_textbook_and_brute_force(capsys):
    doc = run_json(capsys, str(SPRINKLER), "--evidence", "wet_grass=true")
    assert doc["engine"] == "exact" and doc["exact"] is True
    assert set(doc["marginals"]) == {"cloudy", "sprinkler", "rain"}  # no hard-evidence node
    assert doc["marginals"]["rain"]["true"] == pytest.approx(0.7079, abs=5e-5)
    assert doc["marginals"]["sprinkler"]["true"] == pytest.approx(0.4298, abs=5e-5)
    truth = enumerate_posteriors(SPRINKLER, {"wet_grass": "true"}, {})
    for node, dist in doc["marginals"].items():
        np.testing.assert_allclose(list(dist.values()), truth[node], atol=1e-12)


def test_asia_with_hard_and_soft_evidence(capsys):
    doc = run_json(capsys, str(ASIA), "--evidence", "xray=yes", "--soft", "dysp=0.8,0.2",
                   "--evidence", "asia=yes")
    truth = enumerate_posteriors(ASIA, {"xray": "yes", "asia": "yes"}, {"dysp": [0.8, 0.2]})
    assert "xray" not in doc["marginals"] and "dysp" in doc["marginals"]
    for node, dist in doc["marginals"].items():
        assert list(dist) == list(load_bayesnet(ASIA).node(node).states)
        np.testing.assert_allclose(list(dist.values()), truth[node], atol=1e-12)


def test_paper_size_example_sums_to_one(capsys):
    soft = [f"--soft=distance{i}=0.{i + 1},0.5" for i in range(8)]
    doc = run_json(capsys, str(PAPER), *soft, "--evidence", "previous_behavior=turn_left")
    assert len(doc["marginals"]) == 19
    for dist in doc["marginals"].values():
        assert sum(dist.values()) == pytest.approx(1.0, abs=1e-12)


def test_plain_output_is_a_table(capsys):
    assert main(["infer", str(SPRINKLER), "--evidence", "wet_grass=true"]) == 0
    out = capsys.readouterr().out
    assert "engine: exact (exact)" in out and "evidence: wet_grass=true" in out
    assert any(line.split()[:3] == ["rain", "true", "0.7079"] for line in out.splitlines())


@pytest.mark.parametrize("argv, expected", [
    (["--evidence", "wet_grass"], "--evidence wet_grass: expected NODE=STATE"),
    (["--evidence", "wet_gras=true"], "unknown evidence node 'wet_gras' (did you mean 'wet_grass'?)"),
    (["--evidence", "rain=ture"], "unknown state of node 'rain' 'ture' (did you mean 'true'?)"),
    (["--soft", "rain=0.5"], "--soft rain=0.5: node 'rain' has 2 states"),
    (["--soft", "rain=0.5,x"], "--soft rain=0.5,x: 'x' is not a number"),
    (["--soft", "rain=0,0"], "likelihoods are all zero"),
    (["--soft", "rain=-1,2"], "must be finite and non-negative"),
    # Python's float() reads these; a file may not hold them, and 1_0 would be ten
    (["--soft", "rain=1_0,1"], "--soft rain=1_0,1: '1_0' is not a number"),
    (["--soft", "rain=inf,1"], "'inf' is not a number"),
    (["--soft", "rain=nan,1"], "'nan' is not a number"),
    (["--evidence", "rain=true", "--soft", "rain=1,2"], "node 'rain' is given evidence twice"),
    (["--engine", "exakt"], "--engine: unknown engine 'exakt' (did you mean 'exact'?)"),
    (["--evidence", "sprinkler=false", "--evidence", "rain=false", "--evidence", "wet_grass=true"],
     "has probability zero"),
])
def test_bad_input_exits_2_with_a_message(capsys, argv, expected):
    assert main(["infer", str(SPRINKLER), *argv]) == 2
    err = capsys.readouterr().err
    assert expected in err
    assert "Traceback" not in err and len(err.splitlines()) == 1


def test_missing_and_broken_network_files(capsys, tmp_path):
    assert main(["infer", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml: file not found" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("nodes:\n  - name: a\n    states: [x]\n    cpt: [2]\n")
    assert main(["infer", str(bad)]) == 2
    assert "bad.yaml: nodes[0] (a).cpt" in capsys.readouterr().err


def test_subprocess_exit_code_and_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "bayesarb", "infer", str(SPRINKLER), "--evidence", "x=y"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "unknown evidence node 'x'" in proc.stderr and "Traceback" not in proc.stderr


def test_help_and_plugin_host_import_nothing_heavy():
    code = (
        "import sys, contextlib, io\n"
        "import bayesarb.cli\n"
        f"heavy = {HEAVY!r}\n"
        "after_cli = [m for m in heavy if m in sys.modules]\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        bayesarb.cli.main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        "from bayesarb.plugins import get_host\n"
        "host = get_host()\n"
        "after_host = [m for m in heavy if m in sys.modules]\n"
        "print(after_cli, after_host, 'exact' in host.names('engine'))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["[]", "[]", "True"], proc.stdout


IMPOSSIBLE = """name: z
nodes:
  - {name: a, states: [t, f], cpt: [1.0, 0.0]}
  - {name: b, states: [t, f], parents: [a], cpt: [[1.0, 0.0], [0.5, 0.5]]}
"""
STUCK = """name: stuck
temporal: {carried: [m]}
nodes:
  - {name: m, states: [a, b], parents: [m@prev], cpt: [[1.0, 0.0], [0.0, 1.0]]}
  - {name: s, states: [x, y], parents: [m], cpt: [[1.0, 0.0], [0.0, 1.0]]}
"""


@pytest.mark.parametrize("engine", ["exact", "pomegranate"])
def test_evidence_of_probability_zero_names_the_file_and_the_row_whatever_the_engine(
        engine: str, tmp_path: Path, capsys) -> None:
    # pomegranate's refusal named no file, and neither engine named the --sequence row
    net = tmp_path / "z.yaml"
    net.write_text(IMPOSSIBLE)
    assert main(["infer", str(net), "--engine", engine, "--evidence", "b=f"]) == 2
    err = capsys.readouterr().err
    assert f"{net}: the evidence" in err and "probability zero" in err, err
    seq = tmp_path / "rows.yaml"
    seq.write_text("- {}\n- {b: f}\n")
    assert main(["infer", str(net), "--engine", engine, "--sequence", str(seq)]) == 2
    err = capsys.readouterr().err
    assert f"{seq}: [1]: the evidence" in err and "probability zero" in err, err


def test_a_temporal_row_impossible_after_the_rows_before_it_is_named_without_virtual_nodes(
        tmp_path: Path, capsys) -> None:
    # the message showed the filter's own evidence ('@prev~[1.0, 0.0]') and no row
    net, seq = tmp_path / "stuck.yaml", tmp_path / "rows.yaml"
    net.write_text(STUCK)
    seq.write_text("- {s: x}\n- {s: y}\n")
    assert main(["infer", str(net), "--sequence", str(seq)]) == 2
    err = capsys.readouterr().err
    assert f"{seq}: [1]: the evidence s=y has probability zero" in err and "given the rows before it" in err, err
    assert "@prev" not in err


@pytest.mark.parametrize("row, hint", [("{flag: true}", "unquoted true is a boolean in YAML: quote it ('true')"),
                                       ("{code: 1}", "a number is not a name: quote it")])
def test_a_sequence_state_yaml_did_not_read_as_a_name_says_to_quote_it(row: str, hint: str, tmp_path: Path,
                                                                        capsys) -> None:
    # the message said 'got True' and no more: the states are named "true" and "1"
    net, seq = tmp_path / "b.yaml", tmp_path / "rows.yaml"
    net.write_text('name: b\nnodes:\n  - {name: flag, states: ["true", "false"], cpt: [0.5, 0.5]}\n'
                   '  - {name: code, states: ["1", "2"], cpt: [0.5, 0.5]}\n')
    seq.write_text(f"- {row}\n")
    assert main(["infer", str(net), "--sequence", str(seq)]) == 2
    err = capsys.readouterr().err
    assert f"{seq}: [0]." in err and hint in err, err


@pytest.mark.parametrize("text", ["", "# only a comment\n", "~\n"])
def test_an_empty_sequence_file_is_said_to_be_empty(text: str, tmp_path: Path, capsys) -> None:
    # it said "must be a list of rows (one mapping per tick), got NoneType"
    net, seq = tmp_path / "stuck.yaml", tmp_path / "rows.yaml"
    net.write_text(STUCK)
    seq.write_text(text)
    assert main(["infer", str(net), "--sequence", str(seq)]) == 2
    err = capsys.readouterr().err
    assert f"{seq}: the file is empty; an evidence sequence is a list of rows" in err, err
    assert "NoneType" not in err
