"""``bayesarb engines compare``: table, JSON, evidence options and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from bayesarb.bayesnet import load_bayesnet
from bayesarb.cli import main
from bayesarb.commands.engines_compare import random_evidence_rows
from bayesarb.plugins import get_host

NETWORK = {
    "name": "chain3",
    "nodes": [
        {"name": "a", "states": ["near", "far"], "cpt": [0.5, 0.5]},
        {"name": "b", "states": ["x", "y", "z"], "parents": ["a"], "cpt": [[0.7, 0.2, 0.1], [0.1, 0.3, 0.6]]},
        {"name": "c", "states": ["on", "off"], "parents": ["b"], "cpt": [[0.9, 0.1], [0.5, 0.5], [0.2, 0.8]]},
        {"name": "r", "states": ["p", "q"], "cpt": [0.3, 0.7]},
        {"name": "d", "states": ["u", "v"], "parents": ["r", "b"],
         "cpt": [[[0.6, 0.4], [0.5, 0.5], [0.1, 0.9]], [[0.2, 0.8], [0.95, 0.05], [0.4, 0.6]]]},
    ],
}


@pytest.fixture
def network(tmp_path):
    path = tmp_path / "chain3.yaml"
    path.write_text(yaml.safe_dump(NETWORK))
    return path


def test_json_document(network, capsys):
    code = main(["engines", "compare", str(network), "--random-evidence", "6", "--seed", "4",
                 "--repeats", "3", "--json"])
    out = capsys.readouterr().out
    assert code == 0
    doc = json.loads(out)
    assert doc["network"] == "chain3" and doc["evidence_rows"] == 6 and doc["seed"] == 4
    assert set(doc["engines"]) == set(get_host().names("engine"))
    for name, entry in doc["engines"].items():
        assert set(entry) >= {"exact", "max_abs_diff", "median_latency_us", "batch_rows_per_s"}
        assert entry["median_latency_us"] > 0 and entry["batch_rows_per_s"] > 0
        # A polytree: every engine, exact or loopy BP, agrees with the reference.
        assert entry["max_abs_diff"] < 1e-5
    assert doc["engines"]["pomegranate"]["exact"] is False
    assert doc["reference"] in ("exact", "brute-force enumeration")


def test_table_with_given_evidence(network, capsys):
    code = main(["engines", "compare", str(network), "--evidence", "c=off", "--soft", "a=0.2,1",
                 "--repeats", "2"])
    out = capsys.readouterr().out
    assert code == 0
    assert "1 evidence row(s)" in out
    lines = out.splitlines()
    assert lines[1].split()[:2] == ["ENGINE", "EXACT"]
    pomegranate = next(line for line in lines if line.startswith("pomegranate"))
    assert pomegranate.split()[1] == "no"


@pytest.mark.parametrize("argv, message", [
    (["--evidence", "bb=x"], "did you mean 'b'"),
    (["--evidence", "b=w"], "unknown state of node 'b'"),
    (["--evidence", "b"], "expected NODE=STATE"),
    (["--soft", "a=1,2,3"], "got 3 likelihood(s)"),
    (["--soft", "a=1,x"], "not a number"),
    (["--soft", "a=0,0"], "all zero"),
    (["--random-evidence", "-1"], "--random-evidence"),
])
def test_bad_evidence_is_exit_2_with_a_message(network, capsys, argv, message):
    code = main(["engines", "compare", str(network), "--repeats", "1", *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert message in err and "Traceback" not in err


def test_impossible_evidence_is_exit_2(tmp_path, capsys):
    doc = {"name": "copy", "nodes": [
        {"name": "a", "states": ["on", "off"], "cpt": [0.5, 0.5]},
        {"name": "b", "states": ["on", "off"], "parents": ["a"], "cpt": [[1.0, 0.0], [0.0, 1.0]]}]}
    path = tmp_path / "copy.yaml"
    path.write_text(yaml.safe_dump(doc))
    code = main(["engines", "compare", str(path), "--evidence", "a=on", "--evidence", "b=off", "--repeats", "1"])
    assert code == 2
    assert "probability zero" in capsys.readouterr().err


def test_random_rows_are_seeded_possible_and_share_a_pattern(network):
    model = load_bayesnet(network)
    rows = random_evidence_rows(model, 5, seed=9)
    assert rows == random_evidence_rows(model, 5, seed=9)
    assert rows != random_evidence_rows(model, 5, seed=10)
    assert all(set(r.soft) == {"a", "r"} for r in rows)  # every root gets soft evidence
    assert all(set(r.hard) == set(rows[0].hard) and r.hard for r in rows)
    model.batch(rows)  # one pattern: batchable


def test_pick_engines_and_pass_options(network, capsys):
    code = main(["engines", "compare", str(network), "--rows", "4", "--repeats", "2", "--engines", "exact",
                 "--engine-option", "exact.cache=false", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and list(doc["engines"]) == ["exact"] and doc["evidence_rows"] == 4
    assert doc["engines"]["exact"]["max_abs_diff"] < 1e-12


@pytest.mark.parametrize("argv, message", [
    (["--engines", "exakt"], "--engines: unknown engine 'exakt' (did you mean 'exact'?)"),
    (["--engines", "exact", "--engine-option", "exact.sample=3"], "--engine-option exact.sample"),
    (["--engines", "exact", "--engine-option", "pomegranate.max_iter=3"], "unknown engine in --engine-option"),
    (["--engine-option", "max_iter=3"], "expected NAME.KEY=VALUE"),
    (["--budget", "0"], "--budget"),
])
def test_bad_engine_choices_are_exit_2(network, capsys, argv, message):
    code = main(["engines", "compare", str(network), "--repeats", "1", *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and "internal error" not in err, err


def test_an_engine_over_its_budget_skips_the_rest_with_a_note(network, capsys):
    import time

    from bayesarb.interfaces import InferenceEngine
    from bayesarb.plugins import PluginHost, reset_host
    import bayesarb

    class Slow(InferenceEngine):
        name = "slow"

        def posteriors(self, evidence=None):
            time.sleep(0.05)
            return get_host().create("engine", "exact", self.model).posteriors(evidence)

    class Plugin:
        @bayesarb.hookimpl
        def bayesarb_register_engines(self, register):
            register("slow", Slow)

    host = PluginHost()
    host.register_plugin(Plugin(), "slow")
    reset_host(host)
    try:
        code = main(["engines", "compare", str(network), "--rows", "40", "--repeats", "50", "--engines",
                     "exact,slow", "--budget", "0.3", "--json"])
        doc = json.loads(capsys.readouterr().out)
        code_text = main(["engines", "compare", str(network), "--rows", "40", "--repeats", "50", "--engines",
                          "exact,slow", "--budget", "0.3"])
        out = capsys.readouterr().out
    finally:
        reset_host(None)
    assert code == 0 and code_text == 0
    slow, exact = doc["engines"]["slow"], doc["engines"]["exact"]
    assert "skipped" not in exact and exact["batch_rows_per_s"] > 0
    # 0.3 s at 0.05 s a query: about 7 of the 40 rows, nothing timed, no batch
    assert slow["skipped"].startswith("over its 0.3 s budget")
    checked = int(slow["skipped"].split(": ")[1].split(" of ")[0])
    assert 1 <= checked < 40
    assert slow["max_abs_diff"] < 1e-12 and slow["batch_rows_per_s"] is None
    assert "engine 'slow' over its 0.3 s budget" in out


@pytest.mark.parametrize("extra", [["--rows", "3"], []])
def test_a_temporal_network_is_refused_naming_the_file(extra: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    # random rows gave evidence on the filter's virtual '@next' ("give evidence on the slice's own
    # nodes", which nobody had), and without rows the batch's refusal named no file
    tracker = Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "tracker.yaml"
    assert main(["engines", "compare", str(tracker), "--repeats", "1", "--no-progress", *extra]) == 2
    err = capsys.readouterr().err
    assert f"{tracker}: network 'tracker' is temporal" in err and "infer NETWORK --sequence" in err, err
    assert "@next" not in err
