"""Writes motion_bayes.yaml, the motion-aware model's Bayesian network (docs/models.md).

Run: ``python framework/bayesarb/models/build_motion_bayes.py``. The numbers are the
model's; each is explained in docs/models.md ("The motion-aware model").
"""

from __future__ import annotations

from pathlib import Path

import yaml

MOTION = ["none", "static", "crossing", "oncoming", "same_way"]

#: P(obstacle_t | obstacle_t-1): an obstacle keeps its motion class; one that appears
#: comes from none; a class is left mostly to none (the obstacle goes out of range)
STAY = 0.85
APPEAR = 0.04
#: P(motion_seen = the true class): the perception's hit rate (benchmarks/motion_perception.py)
HIT = 0.7


def transition() -> list[list[float]]:
    rows = []
    for prev in MOTION:
        if prev == "none":
            row = [1.0 - 4 * APPEAR] + [APPEAR] * 4
        else:
            row = [0.0] * len(MOTION)
            row[MOTION.index(prev)] = STAY
            row[0] = 0.09
            rest = (1.0 - STAY - 0.09) / 3
            for k in range(1, len(MOTION)):
                if MOTION[k] != prev:
                    row[k] = rest
        rows.append(row)
    return rows


def sensor_model() -> list[list[float]]:
    rows = []
    for true in MOTION:
        if true == "none":
            row = [0.96] + [0.01] * 4
        else:
            # seen as none (out of the presence threshold) now and then, else a hit, else
            # any other motion class
            row = [0.05] + [0.0] * 4
            for k in range(1, len(MOTION)):
                row[k] = HIT if MOTION[k] == true else (0.95 - HIT) / 3
        rows.append(row)
    return rows


ENCOUNTER = ["clear", "fresh", "known_in_sight", "known_out_of_sight"]
#: P(encounter_t | encounter_t-1). A sighting ahead after a clear spell is *fresh*. Fresh
#: keeps more of itself (FRESH_STAY) than known-in-sight does (1 - KNOWN_LOSE), so while
#: the obstacle stays in sight the filter stays on fresh (about 0.86); once it is lost
#: (FRESH_LOST, and the out-of-sight likelihood) the obstacle is *known*, in sight or out
#: of it, and a known obstacle seen again is not fresh. It is forgotten after about
#: 1 / KNOWN_FORGET ticks out of sight. (A fresh state that expired while still in sight
#: — KNOWN_LOSE below 1 - FRESH_STAY — did worse on the tuning seeds: docs/models.md.)
NEW_SIGHTING = 0.1
FRESH_STAY = 0.93
FRESH_LOST = 0.05
KNOWN_LOSE = 0.2
KNOWN_FORGET = 0.05
#: P(ahead_seen = yes | encounter): in sight or not
IN_SIGHT, OUT_OF_SIGHT = 0.95, 0.05


def encounter_transition() -> list[list[float]]:
    return [[1.0 - NEW_SIGHTING, NEW_SIGHTING, 0.0, 0.0],
            [0.0, FRESH_STAY, 1.0 - FRESH_STAY - FRESH_LOST, FRESH_LOST],
            [0.0, 0.0, 1.0 - KNOWN_LOSE, KNOWN_LOSE],
            [KNOWN_FORGET, 0.0, KNOWN_LOSE, 1.0 - KNOWN_LOSE - KNOWN_FORGET]]


def ahead_model() -> list[list[float]]:
    """P(ahead_seen | encounter): seen in the two in-sight states, not in the others."""
    return [[1.0 - OUT_OF_SIGHT, OUT_OF_SIGHT], [1.0 - IN_SIGHT, IN_SIGHT], [1.0 - IN_SIGHT, IN_SIGHT],
            [1.0 - OUT_OF_SIGHT, OUT_OF_SIGHT]]


#: P(moving_away_t | moving_away_t-1): an obstacle ahead seen moving away on its own
#: (``receding``, which catches it on about half its ticks) is believed to keep doing so
#: for a few ticks; with nothing seen the node settles at AWAY_START / (AWAY_START +
#: AWAY_END) = 0.4 yes, so "no" stays the most probable state. The paper's turns act only
#: while it is "no": an obstacle that moves ahead of the robot the way it goes is not
#: one to turn off the way to the light for. Chosen on the tuning seeds from a plateau
#: (0.15/0.25 to 0.3/0.45 alike; docs/models.md).
AWAY_START = 0.2
AWAY_END = 0.3
#: P(receding | moving_away): the perception's reading, taken nearly at its word (rows sum to 1)
RECEDING_HIT, RECEDING_MISS = 0.95, 0.05


def yield_cpt() -> list[list[list[list[float]]]]:
    """back_away when the sighting ahead is fresh, nothing is near behind and it is not
    seen moving away."""
    return [[[[0.02, 0.98] if (e == "fresh" and b == "no" and r == "no") else [0.98, 0.02]
              for r in ("no", "yes")] for b in ("no", "yes")] for e in ENCOUNTER]


def build() -> dict:
    return {
        "extends": "bayesarb:paper_bayes",
        "name": "khepera-motion",
        "description": "the paper's network plus a filtered motion class of the nearest obstacle and what to do about it",
        "add_states": {"previous_behavior": {"back_away": "none"}},
        "temporal": {"carried": ["obstacle", "encounter", "moving_away"],
                     "initial": {"obstacle": [0.96, 0.01, 0.01, 0.01, 0.01], "encounter": [0.97, 0.01, 0.01, 0.01], "moving_away": [0.9, 0.1]}},
        "nodes": [
            {"name": "obstacle", "states": MOTION, "parents": ["obstacle@prev"], "cpt": transition(),
             "description": "how the nearest obstacle moves in the world (carried from tick to tick)"},
            {"name": "motion_seen", "states": MOTION, "parents": ["obstacle"], "cpt": sensor_model(),
             "description": "the khepera-motion perception's reading of it (soft evidence)"},
            {"name": "encounter", "states": ENCOUNTER, "parents": ["encounter@prev"], "cpt": encounter_transition(),
             "description": "whether an obstacle ahead has just come into sight (carried from tick to tick)"},
            {"name": "ahead_seen", "states": ["no", "yes"], "parents": ["encounter"], "cpt": ahead_model(),
             "description": "a front sensor reads near (soft evidence)"},
            {"name": "behind_seen", "states": ["no", "yes"], "cpt": [0.9, 0.1],
             "description": "a rear sensor reads near, or reversing gains nothing (soft evidence)"},
            {"name": "moving_away", "states": ["no", "yes"], "parents": ["moving_away@prev"],
             "cpt": [[1.0 - AWAY_START, AWAY_START], [AWAY_END, 1.0 - AWAY_END]],
             "description": "the obstacle ahead moves away on its own (carried from tick to tick)"},
            {"name": "receding", "states": ["no", "yes"], "parents": ["moving_away"], "cpt": [[RECEDING_HIT, RECEDING_MISS], [RECEDING_MISS, RECEDING_HIT]],
             "description": "what the front sensors see moves away on its own (soft evidence)"},
            {"name": "yield_to", "states": ["no", "back_away"], "parents": ["encounter", "behind_seen", "receding"],
             "cpt": yield_cpt(), "description": "make room: back off from what has just come into sight ahead"},
        ],
        "effects": [
            *({"node": node, "gate": {"distance_of_obstacles": "approach", "moving_away": "no"}, "behaviors": {state: state}}
              for node, state in (("left_turn", "turn_left"), ("right_turn", "turn_right"), ("go_ahead", "go_straight"))),
            {"node": "yield_to", "gate": {}, "behaviors": {"back_away": "back_away"}, "weight": 2},
            {"node": "yield_to", "gate": {}, "behaviors": {"no": "back_away"}, "weight": -2},
        ],
    }


if __name__ == "__main__":
    here = Path(__file__).with_name("motion_bayes.yaml")
    text = "# Generated by build_motion_bayes.py: edit the script, not this file. Reasoning: docs/models.md\n"
    text += yaml.safe_dump(build(), sort_keys=False, default_flow_style=None, width=110)
    here.write_text(text)
    print(f"wrote {here}")
