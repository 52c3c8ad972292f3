"""Generate ``paper_bayes.yaml``, the Bayesian network of the paper's section 3.1.

The paper names the nodes and the gate but gives no CPT numbers; every number here is
ours and is explained in ``docs/models.md``. The CPTs are written out in the plain nested
form (no rule plugin is needed to read the file); this script is how they were made, so
a change of reasoning is a change here, regenerated with::

    python scenarios/models/build_paper_bayes.py

Node and state names follow the Khepera kit's perception contract
(``bayesarb_khepera.perception.EVIDENCE_NODES``).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import yaml

HERE = Path(__file__).resolve().parent

SECTORS = ("left", "front", "right", "rear")
# which IR sensors look into which sector (sensor 0 left, 2-3 front, 5 right, 6-7 rear)
SECTOR_WEIGHTS = {
    "left": {0: 1.0, 1: 0.6},
    "front": {1: 0.4, 2: 1.0, 3: 1.0, 4: 0.4},
    "right": {5: 1.0, 4: 0.6},
    "rear": {6: 1.0, 7: 1.0},
}
BEHAVIORS = ("go_straight", "turn_left", "turn_right", "follow_light", "none")
LEFT_OBJECT = ("front2left", "left", "rear2left", "none")
RIGHT_OBJECT = ("front2right", "right", "rear2right", "none")
FRONT_OBJECT = ("left2front", "front", "right2front", "none")
REAR_OBJECT = ("left2rear", "rear", "right2rear", "none")


def uniform(n: int) -> list[float]:
    return [round(1.0 / n, 12)] * (n - 1) + [round(1.0 - (n - 1) * round(1.0 / n, 12), 12)]


def normalise(v: list[float]) -> list[float]:
    s = sum(v)
    out = [round(x / s, 9) for x in v]
    out[-1] = round(1.0 - sum(out[:-1]), 9)
    return out


def position_cpt() -> list:
    """P(position_of_obstacles | distance0..7): the sector whose sensors read near."""
    states = SECTORS + ("none",)

    def row(near: tuple[int, ...]) -> list[float]:
        score = {s: sum(w for k, w in SECTOR_WEIGHTS[s].items() if near[k]) for s in SECTORS}
        if not any(near):
            return normalise([0.025] * 4 + [0.9])
        v = [score[s] + 0.05 for s in SECTORS] + [0.02]
        return normalise(v)

    def nest(prefix: tuple[int, ...]) -> list:
        if len(prefix) == 8:
            return row(prefix)
        # state order of distanceK is [near, far]: index 0 = near
        return [nest(prefix + (1,)), nest(prefix + (0,))]

    del states
    return nest(())


def turn_probability(position: str, side_obj: str, front_obj: str, previous: str, toward: str) -> float:
    """P(turn toward ``toward`` is the right avoidance) for left_turn / right_turn.

    ``toward`` is "left" or "right"; ``side_obj`` is the direction change seen on the
    *other* side (an obstacle on the right is avoided by turning left).
    """
    away = "right" if toward == "left" else "left"  # the side the obstacle is on when we should turn `toward`
    base = {away: 0.85, "front": 0.5, toward: 0.05, "rear": 0.1, "none": 0.05}[position]
    p = base
    # the obstacle on the far side, moving: coming from the front along that side passes us
    # by (less need to turn), coming from the rear along it overtakes us (turn away)
    p += {f"front2{away}": -0.2, away: 0.05, f"rear2{away}": 0.1, "none": 0.0}[side_obj]
    # an obstacle crossing in front: moving from our `toward` side to the front means it
    # heads for the `away` side, so we should pass behind it by turning `toward`
    p += {f"{toward}2front": 0.3, "front": 0.0, f"{away}2front": -0.3, "none": 0.0}[front_obj]
    # hysteresis: keep turning the way we turned, so that the robot does not dither
    if previous == f"turn_{toward}":
        p += 0.15
    elif previous == f"turn_{away}":
        p -= 0.15
    return min(0.97, max(0.03, p))


def turn_cpt(toward: str) -> list:
    side = RIGHT_OBJECT if toward == "left" else LEFT_OBJECT
    out = []
    for position in SECTORS + ("none",):
        a = []
        for s in side:
            b = []
            for f in FRONT_OBJECT:
                c = []
                for prev in BEHAVIORS:
                    p = turn_probability(position, s, f, prev, toward)
                    c.append([round(1 - p, 9), round(p, 9)])
                b.append(c)
            a.append(b)
        out.append(a)
    return out


def ahead_cpt() -> list:
    """P(go_ahead | position, rear_object): something approaching from behind -> drive on."""
    out = []
    for position in SECTORS + ("none",):
        rows = []
        for r in REAR_OBJECT:
            p = {"rear": 0.85, "left": 0.15, "right": 0.15, "front": 0.03, "none": 0.05}[position]
            p += {"left2rear": 0.1, "rear": 0.05, "right2rear": 0.1, "none": 0.0}[r]
            p = min(0.97, max(0.03, p))
            rows.append([round(1 - p, 9), round(p, 9)])
        out.append(rows)
    return out


def build() -> dict:
    nodes = []
    for k in range(8):
        nodes.append({"name": f"distance{k}", "states": ["near", "far"], "cpt": [0.5, 0.5],
                      "description": f"IR sensor {k} sees an obstacle within range (soft evidence)"})
    nodes.append({"name": "distance_of_obstacles", "states": ["approach", "go_away"], "cpt": [0.5, 0.5],
                  "description": "the obstacle is getting nearer or going away (soft evidence from the IR trend)"})
    nodes.append({"name": "previous_behavior", "states": list(BEHAVIORS), "cpt": uniform(len(BEHAVIORS)),
                  "description": "the behavior that ran at the previous tick (hard evidence)"})
    for name, states in (("left_object", LEFT_OBJECT), ("right_object", RIGHT_OBJECT),
                         ("front_object", FRONT_OBJECT), ("rear_object", REAR_OBJECT)):
        nodes.append({"name": name, "states": list(states), "cpt": uniform(len(states)),
                      "description": "direction change of the obstacle (soft evidence from the sensor history)"})
    nodes.append({"name": "position_of_obstacles", "states": list(SECTORS) + ["none"],
                  "parents": [f"distance{k}" for k in range(8)], "cpt": position_cpt(),
                  "description": "the sector the obstacle is in, from the eight distance nodes"})
    nodes.append({"name": "left_turn", "states": ["no_turn", "turn_left"],
                  "parents": ["position_of_obstacles", "right_object", "front_object", "previous_behavior"],
                  "cpt": turn_cpt("left"), "description": "effect: turning left avoids the obstacle"})
    nodes.append({"name": "right_turn", "states": ["no_turn", "turn_right"],
                  "parents": ["position_of_obstacles", "left_object", "front_object", "previous_behavior"],
                  "cpt": turn_cpt("right"), "description": "effect: turning right avoids the obstacle"})
    nodes.append({"name": "go_ahead", "states": ["no", "go_straight"],
                  "parents": ["position_of_obstacles", "rear_object"],
                  "cpt": ahead_cpt(), "description": "effect: driving on escapes an obstacle from behind"})
    effects = [
        {"node": "left_turn", "gate": {"distance_of_obstacles": "approach"}, "behaviors": {"turn_left": "turn_left"}},
        {"node": "right_turn", "gate": {"distance_of_obstacles": "approach"}, "behaviors": {"turn_right": "turn_right"}},
        {"node": "go_ahead", "gate": {"distance_of_obstacles": "approach"}, "behaviors": {"go_straight": "go_straight"}},
    ]
    return {"name": "min-cho-avoidance", "nodes": nodes, "effects": effects}


class _Dumper(yaml.SafeDumper):
    pass


def _flow_lists(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    flow = all(not isinstance(x, (list, dict)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_Dumper.add_representer(list, _flow_lists)


def main() -> None:
    doc = build()
    text = ("# Generated by build_paper_bayes.py: edit the script, not this file. Reasoning: docs/models.md\n"
            + yaml.dump(doc, Dumper=_Dumper, sort_keys=False, width=120))
    (HERE / "paper_bayes.yaml").write_text(text)


if __name__ == "__main__":
    main()
