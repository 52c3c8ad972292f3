"""``bayesarb learn`` from the command line: learned CPTs against a count done by hand
on a hand-made data set, EM's printed log-likelihood, the held-out evaluation against
enumeration, the output file, and every bad input the command must refuse."""

from __future__ import annotations

import itertools
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from bayesarb.bayesnet import load_bayesnet
from bayesarb.cli import main

ROOT = Path(__file__).resolve().parents[1]
SPRINKLER = ROOT / "scenarios" / "examples" / "sprinkler.yaml"
NODES = ("cloudy", "sprinkler", "rain", "wet_grass")

# a hand-made data set: (cloudy, sprinkler, rain, wet_grass), "t"/"f"
ROWS_A = ["tftt", "tftt", "tfft", "ffff", "fttt", "ftft", "tttt", "ffff"]
ROWS_B = ["ftff", "tftt", "ffft", "ftft"]


def _state(c: str) -> str:
    return "true" if c == "t" else "false"


def write_trace(path: Path, rows: list[str], soft: dict[str, list[float]] | None = None,
                truth_nodes: tuple[str, ...] = NODES) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w") as fh:
        for i, r in enumerate(rows):
            states = {n: _state(c) for n, c in zip(NODES, r) if n in truth_nodes}
            row = {"tick": i, "evidence": {"hard": {}, "soft": dict(soft or {})},
                   "truth": {"time": i * 0.1, "moving": None, "static": None, "states": states}}
            fh.write(json.dumps(row) + "\n")
    return path


def hand_count(rows: list[str], node: str, parents: list[str], alpha) -> dict[tuple[str, ...], list[float]]:
    """θ[u][x] = (count(u, x) + α(u, x)) / Σ_x (count(u, x) + α(u, x)), counted in plain Python."""
    col = {n: i for i, n in enumerate(NODES)}
    out = {}
    for u in itertools.product("tf", repeat=len(parents)):
        num = []
        for x in "tf":
            c = sum(1 for r in rows if r[col[node]] == x and all(r[col[p]] == s for p, s in zip(parents, u)))
            num.append(c + alpha(u, x))
        out[u] = [v / sum(num) for v in num]
    return out


def _cpt_row(model, node: str, u: tuple[str, ...]) -> list[float]:
    idx = tuple(0 if s == "t" else 1 for s in u)
    return model.node(node).cpt[idx].tolist()


def test_counts_match_a_hand_count_with_uniform_pseudo_counts(tmp_path: Path, capsys) -> None:
    a = write_trace(tmp_path / "t" / "proposed-7.jsonl", ROWS_A)
    b = write_trace(tmp_path / "t" / "proposed-9.jsonl", ROWS_B)
    out = tmp_path / "learned.yaml"
    assert main(["learn", str(SPRINKLER), str(a), str(b), "--out", str(out), "--prior", "2",
                 "--prior-mean", "uniform", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["ticks"] == 12 and doc["em"]["used"] is False and doc["seeds"] == [7, 9]
    learned = load_bayesnet(out)
    rows = ROWS_A + ROWS_B
    start = load_bayesnet(SPRINKLER)
    for node in NODES:
        parents = list(start.node(node).parents)
        cells = 2 ** (len(parents) + 1)
        want = hand_count(rows, node, parents, lambda u, x: 2.0 / cells)  # BDeu: ESS / (q r)
        for u, row in want.items():
            assert _cpt_row(learned, node, u) == pytest.approx(row, abs=1e-12), (node, u)
    assert main(["validate", str(out)]) == 0
    text = out.read_text()
    assert "proposed-7.jsonl" in text and "seeds: 7, 9" in text
    assert "equivalent sample size 2 ticks, mean uniform (BDeu)" in text


def test_counts_match_a_hand_count_with_the_starting_network_as_prior(tmp_path: Path) -> None:
    a = write_trace(tmp_path / "a.jsonl", ROWS_A)
    out = tmp_path / "learned.yaml"
    assert main(["learn", str(SPRINKLER), str(a), "--out", str(out), "--prior", "5"]) == 0
    start = load_bayesnet(SPRINKLER)
    learned = load_bayesnet(out)
    # BDe: α(u, x) = ESS · P_0(u, x), P_0 by enumerating the starting network's joint
    joint = {}
    for states in itertools.product("tf", repeat=4):
        value = {n: 0 if s == "t" else 1 for n, s in zip(NODES, states)}
        joint["".join(states)] = start.joint_probability(value)
    col = {n: i for i, n in enumerate(NODES)}
    for node in NODES:
        parents = list(start.node(node).parents)

        def alpha(u, x, node=node, parents=parents):
            return 5.0 * sum(p for k, p in joint.items() if k[col[node]] == x
                             and all(k[col[q]] == s for q, s in zip(parents, u)))

        for u, row in hand_count(ROWS_A, node, parents, alpha).items():
            assert _cpt_row(learned, node, u) == pytest.approx(row, abs=1e-12), (node, u)


def test_em_prints_a_log_likelihood_that_never_decreases(tmp_path: Path, capsys) -> None:
    # rain and cloudy are not recorded; wet_grass is seen through a noisy sensor
    rows = ROWS_A * 5 + ROWS_B * 5
    t = write_trace(tmp_path / "a.jsonl", rows, soft={"wet_grass": [0.8, 0.3]}, truth_nodes=("sprinkler",))
    out = tmp_path / "learned.yaml"
    assert main(["learn", str(SPRINKLER), str(t), "--out", str(out), "--prior", "0", "--keep", "cloudy",
                 "--iterations", "30"]) == 0
    text = capsys.readouterr().out
    values = [float(v) for v in re.findall(r"EM iteration \d+: log-likelihood (-?[\d.]+)", text)]
    assert len(values) >= 2
    assert all(b >= a - 1e-9 for a, b in zip(values, values[1:]))
    assert "cloudy" in out.read_text().split("kept:")[1].splitlines()[0]
    assert load_bayesnet(out).node("cloudy").cpt.tolist() == [0.5, 0.5]


def test_evaluate_matches_enumeration(tmp_path: Path, capsys) -> None:
    train = write_trace(tmp_path / "train.jsonl", ROWS_A * 3)
    lam = [0.9, 0.2]
    held = write_trace(tmp_path / "held.jsonl", ROWS_B, soft={"wet_grass": lam}, truth_nodes=("rain", "cloudy"))
    out = tmp_path / "learned.yaml"
    assert main(["learn", str(SPRINKLER), str(train), "--out", str(out), "--evaluate", str(held), "--json"]) == 0
    ev = json.loads(capsys.readouterr().out)["evaluation"]
    assert ev["ticks"] == len(ROWS_B)
    for key, path in (("hand_set", SPRINKLER), ("learned", out)):
        model = load_bayesnet(path)
        got = ev["networks"][key]
        # by enumeration: P(rain | soft wet grass) and P(cloudy | soft wet grass) is the same every row
        post = {n: np.zeros(2) for n in NODES}
        p_e = {}
        for states in itertools.product((0, 1), repeat=4):
            value = dict(zip(NODES, states))
            w = model.joint_probability(value) * lam[value["wet_grass"]]
            for n in NODES:
                post[n][value[n]] += w
            key_cr = (value["cloudy"], value["rain"])
            p_e[key_cr] = p_e.get(key_cr, 0.0) + w
        col = {n: i for i, n in enumerate(NODES)}
        ll = sum(math.log(p_e[(0 if r[col["cloudy"]] == "t" else 1, 0 if r[col["rain"]] == "t" else 1)])
                 for r in ROWS_B)
        assert got["log_likelihood_per_tick"] == pytest.approx(ll / len(ROWS_B), rel=1e-9)
        for n in ("rain", "cloudy"):
            pred = int(np.argmax(post[n]))
            conf = np.zeros((2, 2), dtype=int)
            for r in ROWS_B:
                conf[0 if r[col[n]] == "t" else 1, pred] += 1
            assert got["confusion"][n]["matrix"] == conf.tolist()
            assert got["accuracy"][n] == pytest.approx(np.trace(conf) / len(ROWS_B))


def test_a_node_that_never_occurs_keeps_its_prior_with_a_warning(tmp_path: Path, capsys) -> None:
    net = tmp_path / "net.yaml"
    text = SPRINKLER.read_text() + """  - name: unused
    states: [a, b, c]
    parents: [wet_grass]
    cpt: [[0.2, 0.3, 0.5], [0.6, 0.3, 0.1]]
"""
    net.write_text(text)
    t = write_trace(tmp_path / "a.jsonl", ROWS_A)
    out = tmp_path / "learned.yaml"
    assert main(["learn", str(net), str(t), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "warning: node 'unused'" in err
    np.testing.assert_allclose(load_bayesnet(out).node("unused").cpt, load_bayesnet(net).node("unused").cpt,
                               atol=1e-12)


def test_unseen_parent_configurations_are_reported(tmp_path: Path, capsys) -> None:
    t = write_trace(tmp_path / "a.jsonl", ["tttt", "tftt"])  # cloudy is always true
    out = tmp_path / "learned.yaml"
    assert main(["learn", str(SPRINKLER), str(t), "--out", str(out)]) == 0
    err = capsys.readouterr().err
    assert "node 'sprinkler': 1 of 2 parent configuration(s) never occur" in err
    # the unseen row (cloudy = false) is the starting network's: the BDe prior's mean
    assert load_bayesnet(out).node("sprinkler").cpt[1].tolist() == pytest.approx([0.5, 0.5])


# -- bad input -------------------------------------------------------------------------------


def _fails(capsys, argv: list[str], *needles: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    for n in needles:
        assert n in err, err
    assert "Traceback" not in err
    return err


def test_traces_from_another_network_are_refused(tmp_path: Path, capsys) -> None:
    t = tmp_path / "other.jsonl"
    t.write_text(json.dumps({"evidence": {"hard": {}, "soft": {}}, "posteriors": {"x": [1.0], "y": [1.0]},
                             "truth": {"states": {}}}) + "\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")],
           "other.jsonl:1", "another network")
    t.write_text(json.dumps({"evidence": {"hard": {}, "soft": {"rain": [0.5, 0.2, 0.3]}},
                             "truth": {"states": {"rain": "true"}}}) + "\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")],
           "evidence.soft.rain", "expected 2 likelihoods")
    t.write_text(json.dumps({"evidence": {"hard": {}, "soft": {}}, "truth": {"states": {"rain": "drizzle"}}}) + "\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")],
           "truth.rain", "'drizzle'")
    t.write_text(json.dumps({"evidence": {"hard": {}, "soft": {}}, "truth": {"states": {"position": "left"}}}) + "\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")],
           "truth.position", "has no node")


def test_traces_without_ground_truth_are_refused(tmp_path: Path, capsys) -> None:
    t = tmp_path / "plain.jsonl"
    t.write_text(json.dumps({"evidence": {"hard": {}, "soft": {"rain": [0.5, 0.2]}}}) + "\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")], "--truth")
    assert not (tmp_path / "o.yaml").exists()


def test_an_empty_trace_set_is_refused(tmp_path: Path, capsys) -> None:
    empty = tmp_path / "empty.jsonl"
    empty.write_text("")
    _fails(capsys, ["learn", str(SPRINKLER), str(empty), "--out", str(tmp_path / "o.yaml")], "no rows")
    folder = tmp_path / "nothing"
    folder.mkdir()
    _fails(capsys, ["learn", str(SPRINKLER), str(folder), "--out", str(tmp_path / "o.yaml")], "no trace")
    _fails(capsys, ["learn", str(SPRINKLER), str(tmp_path / "missing"), "--out", str(tmp_path / "o.yaml")],
           "no such trace")
    bad = tmp_path / "bad.jsonl"
    bad.write_text("{not json\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(bad), "--out", str(tmp_path / "o.yaml")], "bad.jsonl:1")


@pytest.mark.parametrize("row, needles", [
    # each ended in an internal error ('list' object has no attribute 'items', unhashable type)
    ({"evidence": {"hard": ["rain"]}}, ("evidence.hard: must map nodes to states", '["rain"]')),
    ({"evidence": {"soft": "rain"}}, ("evidence.soft: must map nodes to likelihoods", '"rain"')),
    ({"evidence": {"hard": {"rain": ["true"]}}}, ("evidence.hard.rain: state ['true'] is not a state",)),
    ({"evidence": {}, "truth": {"states": {"rain": ["true"]}}}, ("truth.rain: state ['true'] is not a state",)),
    # a truth record that is not one was passed over: 'no row records the ground truth'
    ({"evidence": {}, "truth": {"states": ["rain"]}}, ("truth.states: must map nodes to their true states",)),
    ({"evidence": {}, "truth": [1, 2]}, ("truth: must map 'states'",)),
])
def test_a_trace_row_of_the_wrong_shape_is_refused_with_its_line(tmp_path: Path, capsys, row: dict,
                                                                 needles: tuple[str, ...]) -> None:
    t = write_trace(tmp_path / "a.jsonl", ROWS_A[:2])
    t.write_text(t.read_text() + json.dumps(row) + "\n")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")], f"{t}:3: ", *needles)
    assert not (tmp_path / "o.yaml").exists()


def test_a_trace_that_is_a_fifo_or_a_device_is_named_as_such(tmp_path: Path, capsys) -> None:
    # both were reported 'no such trace file or folder'
    import os

    fifo = tmp_path / "pipe.jsonl"
    os.mkfifo(fifo)
    _fails(capsys, ["learn", str(SPRINKLER), str(fifo), "--out", str(tmp_path / "o.yaml")],
           f"{fifo}: is a FIFO (named pipe), not a regular file")
    _fails(capsys, ["learn", str(SPRINKLER), "/dev/null", "--out", str(tmp_path / "o.yaml")],
           "/dev/null: is a character device, not a regular file")


@pytest.mark.parametrize("twice", ["the same file", "a folder and a file in it"])
def test_a_trace_given_twice_is_refused(tmp_path: Path, capsys, twice: str) -> None:
    # its ticks were counted twice: the learned CPTs weighed that trace double
    t = write_trace(tmp_path / "run" / "trace.jsonl", ROWS_A)
    second = str(t) if twice == "the same file" else str(tmp_path / "run")
    for option in ([], ["--evaluate"]):
        argv = ["learn", str(SPRINKLER), *([str(write_trace(tmp_path / "b.jsonl", ROWS_B))] if option else []),
                *option, str(t), second, "--out", str(tmp_path / "o.yaml")]
        _fails(capsys, argv, f"{t}: is given twice (by {str(t)!r} and {second!r}): its ticks would count twice")
        assert not (tmp_path / "o.yaml").exists()


@pytest.mark.parametrize("vec", [[float("nan"), 1.0], [-1.0, 1.0], [0.0, 0.0], [True, False], [1e400, 1.0]])
def test_soft_evidence_that_is_not_a_likelihood_is_refused_with_its_row(tmp_path: Path, capsys, vec) -> None:
    # NaN, negative and all-zero ones failed later without the file, booleans were learned as 1 and 0
    t = write_trace(tmp_path / "a.jsonl", ROWS_A[:2] + ["tfft"], truth_nodes=("cloudy", "sprinkler"))
    lines = t.read_text().splitlines()
    row = json.loads(lines[2])
    row["evidence"]["soft"]["rain"] = vec
    lines[2] = json.dumps(row)
    t.write_text("\n".join(lines) + "\n")
    for argv in (["learn", str(SPRINKLER), str(t)], ["learn", str(SPRINKLER), str(write_trace(tmp_path / "b.jsonl",
                                                                                               ROWS_A)),
                                                       "--evaluate", str(t)]):
        _fails(capsys, [*argv, "--out", str(tmp_path / "o.yaml")], f"{t}:3: evidence.soft.rain: likelihoods must be",
               f"got {json.loads(json.dumps(vec))!r}")
        assert not (tmp_path / "o.yaml").exists()


def test_a_trace_that_is_not_utf8_is_refused(tmp_path: Path, capsys) -> None:
    t = write_trace(tmp_path / "a.jsonl", ROWS_A)
    t.write_bytes(t.read_bytes() + b"caf\xe9\n")  # used to end in an internal UnicodeDecodeError
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", str(tmp_path / "o.yaml")], f"{t}: not UTF-8 text")


@pytest.mark.parametrize("where", ["TRACES", "--evaluate"])
def test_out_onto_a_trace_is_refused_and_the_trace_kept(tmp_path: Path, capsys, where: str) -> None:
    t = write_trace(tmp_path / "a.jsonl", ROWS_A)
    before = t.read_text()
    argv = ["learn", str(SPRINKLER), str(t)] if where == "TRACES" else [
        "learn", str(SPRINKLER), str(write_trace(tmp_path / "b.jsonl", ROWS_B)), "--evaluate", str(tmp_path)]
    _fails(capsys, [*argv, "--out", str(t)], f"{t}: --out is one of the {where} trace files", "overwrite")
    assert t.read_text() == before  # the learned network used to replace the trace


@pytest.mark.parametrize("onto", ["network", "base"])
def test_out_onto_the_starting_network_is_refused_and_kept(tmp_path: Path, capsys, onto: str) -> None:
    base = tmp_path / "base.yaml"
    base.write_text(SPRINKLER.read_text())
    child = tmp_path / "child.yaml"
    child.write_text(f"extends: {base.name}\n")
    t = write_trace(tmp_path / "a.jsonl", ROWS_A)
    target = child if onto == "network" else base
    before = target.read_text()
    needle = "--out is NETWORK" if onto == "network" else f"--out is a file NETWORK extends ({base})"
    _fails(capsys, ["learn", str(child), str(t), "--out", str(target)], f"{target}: {needle}", "replace")
    assert target.read_text() == before  # the learned network used to replace the one it started from


def test_bad_options_are_refused(tmp_path: Path, capsys) -> None:
    t = write_trace(tmp_path / "a.jsonl", ROWS_A)
    o = str(tmp_path / "o.yaml")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", o, "--learn", "rian"], "rian", "did you mean 'rain'")
    # a repeat was merged and an empty item dropped without a word
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", o, "--learn", "rain,rain"],
           "--learn: node 'rain' is given twice in 'rain,rain'")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", o, "--keep", "rain,,cloudy"],
           "--keep: item 2 of 'rain,,cloudy' is empty")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", o, "--keep", "cloudy,sprinkler,rain,wet_grass"],
           "no node to learn")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", o, "--prior", "-1"], "--prior: must be at least 0")
    _fails(capsys, ["learn", str(SPRINKLER), str(t), "--out", o, "--iterations", "0"], "--iterations")


def test_from_a_traced_episode_to_a_learned_network(tmp_path: Path, capsys) -> None:
    """The whole path on the paper scenario: one episode traced with its ground truth,
    learned (two EM iterations), evaluated on itself."""
    scenario = ROOT / "scenarios" / "paper.yaml"
    run_dir = tmp_path / "run"
    assert main(["run", str(scenario), "--seed", "3", "--out", str(run_dir), "--truth"]) == 0
    capsys.readouterr()
    out = tmp_path / "learned.yaml"
    net = "bayesarb:paper_bayes"
    assert main(["learn", str(net), str(run_dir), "--out", str(out), "--iterations", "2",
                 "--evaluate", str(run_dir)]) == 0
    captured = capsys.readouterr()
    assert "EM iteration 1: log-likelihood" in captured.out
    assert "position_of_obstacles" in captured.out and "hand-set" in captured.out
    assert "warning: node 'left_turn'" in captured.err  # effect nodes: nothing observed depends on them
    assert "--evaluate: 1 of its 1 trace file(s) are training traces too" in captured.err
    assert "not on held-out data" in captured.err
    assert "seeds: 3" in out.read_text()
    assert main(["validate", str(out)]) == 0


def test_evaluate_on_the_training_seeds_is_warned_of(tmp_path: Path, capsys) -> None:
    """Held-out traces that share the training traces' seeds (the same episodes, if the
    scenario is the same) are named in a warning; disjoint seeds give none."""
    scenario = ROOT / "scenarios" / "paper.yaml"
    for name, seed in (("a", 3), ("b", 3), ("c", 4)):
        assert main(["run", str(scenario), "--seed", str(seed), "--out", str(tmp_path / name), "--truth",
                     "--set", "time_limit=2"]) == 0
    capsys.readouterr()
    args = ["learn", "bayesarb:paper_bayes", str(tmp_path / "a"), "--iterations", "1"]
    assert main([*args, "--out", str(tmp_path / "l1.yaml"), "--evaluate", str(tmp_path / "b")]) == 0
    err = capsys.readouterr().err
    assert "--evaluate: its traces share 1 seed(s) with the training traces (3)" in err
    assert "training traces too" not in err
    assert main([*args, "--out", str(tmp_path / "l2.yaml"), "--evaluate", str(tmp_path / "c"), "--json"]) == 0
    captured = capsys.readouterr()
    assert "--evaluate" not in captured.err
    assert not [w for w in json.loads(captured.out)["warnings"] if w.startswith("--evaluate")]


def test_a_temporal_network_is_refused_before_the_traces_are_read(tmp_path: Path, capsys) -> None:
    # the engine's batch refused it once every trace was read, naming no file
    tracker = ROOT / "scenarios" / "examples" / "tracker.yaml"
    _fails(capsys, ["learn", str(tracker), str(tmp_path / "not-read.jsonl"), "--out", str(tmp_path / "o.yaml")],
           f"{tracker}: network 'tracker' is temporal", "independent row")
