"""The Bayesian network loader: every validation error names the file and key path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from bayesarb.bayesnet import Evidence, load_bayesnet
from bayesarb.errors import EvidenceError, ModelError, UnknownNameError

GOOD = {
    "name": "tiny",
    "nodes": [
        {"name": "rain", "states": ["yes", "no"], "cpt": [0.2, 0.8]},
        {"name": "sprinkler", "states": ["on", "off"], "cpt": [0.4, 0.6]},
        {"name": "wet", "states": ["yes", "no"], "parents": ["rain", "sprinkler"],
         "cpt": [[[0.99, 0.01], [0.8, 0.2]], [[0.9, 0.1], [0.0, 1.0]]]},
    ],
}


def write(tmp_path: Path, doc: object, name: str = "net.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc) if not isinstance(doc, str) else doc)
    return path


def variant(changes: dict | None = None) -> dict:
    """A copy of GOOD with ``{(node index, key): value}`` changed."""
    doc = yaml.safe_load(yaml.safe_dump(GOOD))
    for (i, key), value in (changes or {}).items():
        doc["nodes"][i][key] = value
    return doc


def load_error(tmp_path: Path, doc: object) -> str:
    path = write(tmp_path, doc)
    with pytest.raises(ModelError) as info:
        load_bayesnet(path)
    msg = str(info.value)
    assert msg.startswith(str(path)), msg
    return msg


def test_good_network_loads(tmp_path):
    model = load_bayesnet(write(tmp_path, GOOD))
    assert model.node_names == ["rain", "sprinkler", "wet"]
    assert model.node("wet").cpt.shape == (2, 2, 2)
    assert model.node("wet").cpt[1, 0, 0] == 0.9  # rain=no, sprinkler=on, wet=yes
    assert model.topological_order[-1] == "wet"


def test_cycle_is_named_by_its_nodes(tmp_path):
    doc = variant({(0, "parents"): ["wet"], (0, "cpt"): [[0.2, 0.8], [0.5, 0.5]]})
    msg = load_error(tmp_path, doc)
    assert "nodes: the network has a cycle" in msg
    assert "rain" in msg and "wet" in msg and "->" in msg


def test_wrong_cpt_shape(tmp_path):
    msg = load_error(tmp_path, variant({(2, "cpt"): [[0.5, 0.5], [0.5, 0.5]]}))
    assert "nodes[2] (wet).cpt" in msg and "shape [2, 2], expected [2, 2, 2]" in msg
    assert "rain: 2 states" in msg


def test_value_outside_unit_interval(tmp_path):
    msg = load_error(tmp_path, variant({(0, "cpt"): [1.2, -0.2]}))
    assert "nodes[0] (rain).cpt" in msg and "outside [0, 1]" in msg


def test_row_not_summing_to_one_names_the_parent_states(tmp_path):
    cpt = [[[0.99, 0.01], [0.8, 0.2]], [[0.9, 0.3], [0.0, 1.0]]]
    msg = load_error(tmp_path, variant({(2, "cpt"): cpt}))
    assert "nodes[2] (wet).cpt[1][0]" in msg
    assert "rain=no, sprinkler=on" in msg and "sums to 1.2" in msg


def test_unknown_parent_gets_did_you_mean(tmp_path):
    path = write(tmp_path, variant({(2, "parents"): ["rian", "sprinkler"]}))
    with pytest.raises(UnknownNameError) as info:
        load_bayesnet(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: nodes[2] (wet).parents[0]")
    assert "did you mean 'rain'" in msg


def test_duplicate_node(tmp_path):
    doc = variant()
    doc["nodes"].append({"name": "rain", "states": ["a", "b"], "cpt": [0.5, 0.5]})
    msg = load_error(tmp_path, doc)
    assert "nodes[3] (rain).name" in msg and "duplicate node 'rain' (first at nodes[0])" in msg


def test_duplicate_state(tmp_path):
    msg = load_error(tmp_path, variant({(1, "states"): ["on", "on"]}))
    assert "nodes[1] (sprinkler).states" in msg and "duplicate state 'on'" in msg


def test_duplicate_yaml_key(tmp_path):
    text = "name: a\nname: b\nnodes: []\n"
    msg = load_error(tmp_path, text)
    assert "duplicate key 'name'" in msg and "line 2" in msg


def test_broken_yaml_reports_the_line(tmp_path):
    text = "nodes:\n  - name: a\n    states: [x, y\n    cpt: [1, 0]\n"
    msg = load_error(tmp_path, text)
    assert "invalid YAML: line" in msg


def test_non_text_file(tmp_path):
    path = tmp_path / "net.yaml"
    path.write_bytes(b"\x89PNG\x00\x00binary")
    with pytest.raises(ModelError, match=f"{path}: not a text file"):
        load_bayesnet(path)


def test_missing_file(tmp_path):
    path = tmp_path / "absent.yaml"
    with pytest.raises(ModelError, match=f"{path}: file not found"):
        load_bayesnet(path)


def test_missing_cpt_and_unknown_key(tmp_path):
    doc = variant()
    del doc["nodes"][1]["cpt"]
    assert "nodes[1] (sprinkler): node 'sprinkler' has no cpt" in load_error(tmp_path, doc)
    assert "nodes[0]: unknown key(s) ['cpd']" in load_error(tmp_path, variant({(0, "cpd"): 1}))
    assert "a network file must be a mapping" in load_error(tmp_path, "[1, 2]")


def test_effects_are_parsed_and_checked(tmp_path):
    doc = variant()
    doc["effects"] = [{"node": "wet", "gate": {"rain": "yes"}, "behaviors": {"yes": "mop", "no": None}}]
    model = load_bayesnet(write(tmp_path, doc))
    assert model.effects[0].node == "wet" and model.effects[0].gate == (("rain", "yes"),)
    assert model.effects[0].behaviors == {"yes": "mop", "no": None}
    doc["effects"][0]["node"] = "wett"
    path = write(tmp_path, doc)
    with pytest.raises(UnknownNameError, match=r"effects\[0\]\.node: unknown effect node 'wett' \(did you mean 'wet'"):
        load_bayesnet(path)
    doc["effects"][0]["node"] = "wet"
    doc["effects"][0]["gate"] = {"rain": "maybe"}
    path = write(tmp_path, doc)
    with pytest.raises(UnknownNameError, match=r"effects\[0\]\.gate\.rain"):
        load_bayesnet(path)


@pytest.mark.parametrize("effect, needle", [
    # a list of gate states was 'unknown state '['yes', 'no']''; true as a state key was "unknown state 'True'"
    ({"gate": {"rain": ["yes", "no"]}, "behaviors": {"yes": "mop"}},
     "effects[0].gate.rain: must be one state of gate node 'rain', got ['yes', 'no']"),
    ({"gate": {"rain": True}, "behaviors": {"yes": "mop"}}, "got True; unquoted true is a boolean in YAML"),
    ({"behaviors": {True: "mop"}},
     "effects[0].behaviors: must map state names of node 'wet' to modules, got the key True; unquoted true"),
])
def test_an_effect_state_that_is_no_name_is_said_as_such(tmp_path, effect: dict, needle: str) -> None:
    doc = variant()
    doc["effects"] = [{"node": "wet", **effect}]
    assert needle in load_error(tmp_path, doc)


def test_evidence_encoding_checks(tmp_path):
    model = load_bayesnet(write(tmp_path, GOOD))
    hard, soft = model.encode_evidence(Evidence(hard={"rain": "no"}, soft={"wet": [0.2, 0.4]}))
    assert hard == {"rain": 1}
    np.testing.assert_array_equal(soft["wet"], [0.2, 0.4])
    with pytest.raises(UnknownNameError, match="did you mean 'rain'"):
        model.encode_evidence(Evidence(hard={"rian": "no"}))
    with pytest.raises(EvidenceError, match="has 3 values"):
        model.encode_evidence(Evidence(soft={"wet": [0.1, 0.2, 0.3]}))
    with pytest.raises(EvidenceError, match="same nodes"):
        model.batch([Evidence(hard={"rain": "no"}), Evidence(hard={"wet": "no"})])


def test_batch_stacks_rows_and_names_a_bad_row():
    model = load_bayesnet(Path(__file__).resolve().parents[1] / "scenarios" / "examples" / "sprinkler.yaml")
    rng = np.random.default_rng(0)
    states = model.node("rain").states
    rows = [Evidence(hard={"rain": states[int(rng.integers(2))]},
                     soft={"cloudy": rng.random(2).tolist(), "wet_grass": (rng.random(2) + 0.1).tolist()})
            for _ in range(50)]
    batch = model.batch(rows)
    assert batch.size == 50
    np.testing.assert_array_equal(batch.hard["rain"], [states.index(r.hard["rain"]) for r in rows])
    assert batch.hard["rain"].dtype == np.int64
    for k in ("cloudy", "wet_grass"):
        np.testing.assert_array_equal(batch.soft[k], [r.soft[k] for r in rows])
    # state indices are accepted too (checked row by row)
    by_index = model.batch([Evidence(hard={"rain": states.index(r.hard["rain"])}, soft=r.soft) for r in rows])
    np.testing.assert_array_equal(by_index.hard["rain"], batch.hard["rain"])
    bad = list(rows)
    bad[7] = Evidence(hard=rows[7].hard, soft={"cloudy": [-1.0, 1.0], "wet_grass": [1.0, 1.0]})
    with pytest.raises(EvidenceError, match=r"soft evidence on 'cloudy' must be finite and non-negative: \[-1.0, 1.0\]"):
        model.batch(bad)
    bad[7] = Evidence(hard={"rain": "drizzle"}, soft=rows[7].soft)
    with pytest.raises(UnknownNameError, match="drizzle"):
        model.batch(bad)
    bad[7] = Evidence(hard={}, soft=rows[7].soft)
    with pytest.raises(EvidenceError, match="must name the same nodes"):
        model.batch(bad)


@pytest.mark.parametrize("change, key", [
    ({(0, "name"): "ra\x1b[31min"}, "nodes[0].name"),
    ({(1, "states"): ["on\x00", "off"]}, "nodes[1] (sprinkler).states[0]"),
    ({(2, "states"): ["yes", "n\u2028o"]}, "nodes[2] (wet).states[1]"),
])
def test_a_node_or_state_name_with_a_control_character_is_refused(tmp_path, capsys, change: dict, key: str) -> None:
    # node and state names were not checked for control characters (scenario and obstacle
    # names were, by a rule of their own): an escape sequence reached the terminal, the
    # marginals printed by infer and the figures
    from bayesarb.cli import main

    path = write(tmp_path, variant(change))
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert f"{path}: {key}: must not contain a control character (" in out, out
    assert "\x1b" not in out and "\x00" not in out


def test_a_network_name_with_a_control_character_is_refused(tmp_path, capsys) -> None:
    from bayesarb.cli import main

    doc = variant()
    doc["name"] = "tiny\x1b[2J"
    path = write(tmp_path, doc)
    assert main(["validate", str(path)]) == 2
    out = capsys.readouterr().out
    assert f"{path}: name: must not contain a control character ('\\x1b' at position 4)" in out, out
