"""Generate ``paper_bayes.yaml``, the Bayesian network of the paper's section 3.1.

The paper names the nodes and the gate but gives no CPT numbers; every number here is
ours and is explained in ``docs/models.md``. The CPTs are written out in the plain nested
form (no rule plugin is needed to read the file); this script is how they were made, so
a change of reasoning is a change here, regenerated with::

    python framework/bayesarb/models/build_paper_bayes.py framework/bayesarb/models/paper_bayes.yaml

The script writes only to the path it is given (``-`` for standard output). To build a
variant, do not copy the generated file: write a network that says
``extends: bayesarb:paper_bayes`` and changes what differs (docs/format-bayesnet.md).

Node and state names follow the Khepera kit's perception contract
(``bayesarb_khepera.perception.EVIDENCE_NODES``).
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import yaml

# where the nearest obstacle is, by the IR sensor that sees it: 0 left, 1 front-left,
# 2 and 3 front, 4 front-right, 5 right, 6 and 7 rear
POSITIONS = ("left", "front_left", "front", "front_right", "right", "rear")
POSITION_SENSORS = {"left": (0,), "front_left": (1,), "front": (2, 3), "front_right": (4,), "right": (5,),
                    "rear": (6, 7)}
BEHAVIORS = ("go_straight", "turn_left", "turn_right", "follow_light", "none")
LEFT_OBJECT = ("front2left", "left", "rear2left", "none")
RIGHT_OBJECT = ("front2right", "right", "rear2right", "none")
FRONT_OBJECT = ("left2front", "front", "right2front", "none")
REAR_OBJECT = ("left2rear", "rear", "right2rear", "none")
HYSTERESIS = 0.3


def uniform(n: int) -> list[float]:
    return [round(1.0 / n, 12)] * (n - 1) + [round(1.0 - (n - 1) * round(1.0 / n, 12), 12)]


def normalise(v: list[float]) -> list[float]:
    s = sum(v)
    out = [round(x / s, 9) for x in v]
    out[-1] = round(1.0 - sum(out[:-1]), 9)
    return out


def position_cpt() -> list:
    """P(position_of_obstacles | distance0..7): the direction whose sensors read near.

    A direction's score is the share of its sensors that read near; the position is
    spread over the directions in proportion to their scores, with a little left for
    every other state (sensors are noisy). No sensor near: ``none`` with 0.9.
    """

    def row(near: tuple[int, ...]) -> list[float]:
        if not any(near):
            return normalise([1.0 / 60] * len(POSITIONS) + [0.9])
        score = [sum(near[k] for k in POSITION_SENSORS[p]) / len(POSITION_SENSORS[p]) for p in POSITIONS]
        return normalise([x + 0.03 for x in score] + [0.01])

    def nest(prefix: tuple[int, ...]) -> list:
        if len(prefix) == 8:
            return row(prefix)
        # the states of distanceK are [near, far]: index 0 = near
        return [nest(prefix + (1,)), nest(prefix + (0,))]

    return nest(())


def approach_cpt() -> list:
    """P(distance_of_obstacles | position): an obstacle that is near is more likely
    coming nearer than not (0.7), so that the sensor trend must clearly fall before the
    posterior says go_away; with nothing near the prior stays 1/2."""
    return [[0.7, 0.3] if p != "none" else [0.5, 0.5] for p in POSITIONS + ("none",)]


def turn_probability(position: str, side_obj: str, front_obj: str, previous: str, toward: str) -> float:
    """P(turning toward ``toward`` avoids the obstacle), for left_turn and right_turn.

    ``toward`` is "left" or "right"; ``side_obj`` is the direction change seen on the
    *other* side, the one we turn away from.
    """
    away = "right" if toward == "left" else "left"
    base = {
        f"front_{away}": 0.85,  # ahead on the far side: turn away from it
        "front": 0.5,           # dead ahead: either way, decided by motion and hysteresis
        f"front_{toward}": 0.05,
        away: 0.15,             # beside us: driving on escapes it better than turning
        toward: 0.05,
        "rear": 0.05,
        "none": 0.05,
    }[position]
    p = base
    # on the far side, an obstacle moving from our front along that side passes us by;
    # one coming from the rear along it is overtaking us: turn away
    p += {f"front2{away}": -0.15, away: 0.0, f"rear2{away}": 0.1, "none": 0.0}[side_obj]
    # crossing in front: from our `toward` side to the front means it heads for the far
    # side, so we pass behind it by turning `toward`; the other way round, we turn away
    p += {f"{toward}2front": 0.3, "front": 0.0, f"{away}2front": -0.3, "none": 0.0}[front_obj]
    # hysteresis: with an obstacle still there, keep turning the way we turned, so that
    # the robot does not dither
    if position != "none":
        if previous == f"turn_{toward}":
            p += HYSTERESIS
        elif previous == f"turn_{away}":
            p -= HYSTERESIS
    return min(0.97, max(0.03, p))


def turn_cpt(toward: str) -> list:
    side = RIGHT_OBJECT if toward == "left" else LEFT_OBJECT
    out = []
    for position in POSITIONS + ("none",):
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
    """P(go_ahead | position, rear_object): an obstacle beside or behind us that comes
    nearer is escaped by driving on; one ahead is not."""
    out = []
    for position in POSITIONS + ("none",):
        rows = []
        for r in REAR_OBJECT:
            p = {"left": 0.8, "right": 0.8, "rear": 0.85, "front_left": 0.1, "front_right": 0.1,
                 "front": 0.03, "none": 0.05}[position]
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
    nodes.append({"name": "previous_behavior", "states": list(BEHAVIORS), "cpt": uniform(len(BEHAVIORS)),
                  "description": "the behavior that ran at the previous tick (hard evidence)"})
    for name, states in (("left_object", LEFT_OBJECT), ("right_object", RIGHT_OBJECT),
                         ("front_object", FRONT_OBJECT), ("rear_object", REAR_OBJECT)):
        nodes.append({"name": name, "states": list(states), "cpt": uniform(len(states)),
                      "description": "direction change of the obstacle (soft evidence from the sensor history)"})
    nodes.append({"name": "position_of_obstacles", "states": list(POSITIONS) + ["none"],
                  "parents": [f"distance{k}" for k in range(8)], "cpt": position_cpt(),
                  "description": "where the nearest obstacle is, from the eight distance nodes"})
    nodes.append({"name": "distance_of_obstacles", "states": ["approach", "go_away"],
                  "parents": ["position_of_obstacles"], "cpt": approach_cpt(),
                  "description": "the obstacle is getting nearer or going away (soft evidence from the IR trend)"})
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


def render() -> str:
    """The YAML text of the network, with its "generated" header."""
    return ("# Generated by build_paper_bayes.py: edit the script, not this file. Reasoning: docs/models.md\n"
            + yaml.dump(build(), Dumper=_Dumper, sort_keys=False, width=120))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description="Write the paper's Bayesian network (YAML) to OUT.")
    parser.add_argument("out", metavar="OUT", help="the file to write, or - for standard output")
    args = parser.parse_args(argv)
    text = render()
    if args.out == "-":
        sys.stdout.write(text)
    else:
        Path(args.out).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
