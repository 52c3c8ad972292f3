"""Scenario files: schema (pydantic), geometric checks, and the seeded layout.

A scenario names the world plugin and fixes the arena, the obstacles, the goal, the
robot's start, sensor noise, timing and the controller. ``docs/formats.md`` documents
every key. Paths inside a scenario resolve relative to the scenario file.

The seeded layout (random obstacle positions and start poses) is drawn here, not in a
world plugin, so every world shows the same layout for the same seed.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    Strict,
    ValidationError,
    field_validator,
    model_validator,
)

from .errors import ScenarioError, did_you_mean, format_key_path, name_problem, quote_hint
from .fileio import load_yaml, symlink_loop
from .kinds import KIND_SCENARIO, refuse_other_kind
from .limits import limit

__all__ = [
    "Scenario",
    "load_scenario",
    "scenario_from_dict",
    "Layout",
    "sample_layout",
    "Cylinder",
    "MovingObstacleStart",
    "segment_distance",
]


class _Strict(BaseModel):
    # numbers must be finite everywhere; an integer is never read from a bool or a string
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


#: a finite number (an integer is accepted; a bool or a string is not)
Num = Annotated[float, Strict()]
#: an integer (not a bool, not a float, not a string)
Int = Annotated[int, Strict()]
#: true or false (not 0 or 1, not a string such as "no": YAML 1.2 reads an unquoted no as one)
Bool = Annotated[bool, Strict()]
Point = tuple[Num, Num]

#: the fastest a body may be asked to move (m/s): faster crosses the pen in a tick or two
MAX_SPEED = 10.0
#: the largest pen side (m)
MAX_ARENA = 1000.0
#: the largest seed (numpy's seed sequences take any integer; results files keep 64 bits)
MAX_SEED = 2**63 - 1


class PoseSpec(_Strict):
    x: Num
    y: Num
    heading: Num = Field(0.0, description="radians, 0 = +x, counter-clockwise")


class RegionSpec(_Strict):
    """A rectangular start region; heading drawn from ``heading`` (radians) when given
    as [lo, hi], uniformly over the circle when omitted."""

    x: Point
    y: Point
    heading: Point | None = None

    @model_validator(mode="after")
    def _ordered(self) -> "RegionSpec":
        for key in ("x", "y", "heading"):
            if getattr(self, key) is None:
                continue
            lo, hi = getattr(self, key)
            if lo > hi:
                raise ValueError(f"{key}: lower bound {lo} is above upper bound {hi}")
        return self


def _start_kind(value: Any) -> str:
    # a start with list-valued x is a region, otherwise a fixed pose: choosing the branch
    # up front gives errors about the branch the user meant
    if isinstance(value, RegionSpec):
        return "RegionSpec"
    if isinstance(value, Mapping) and isinstance(value.get("x"), (list, tuple)):
        return "RegionSpec"
    return "PoseSpec"


StartSpec = Annotated[
    Union[Annotated[PoseSpec, Tag("PoseSpec")], Annotated[RegionSpec, Tag("RegionSpec")]],
    Discriminator(_start_kind),
]


class ArenaSpec(_Strict):
    """A walled pen from (0, 0) to (width, height), plus optional inner wall segments."""

    width: Num = Field(1.0, gt=0, le=MAX_ARENA)
    height: Num = Field(1.0, gt=0, le=MAX_ARENA)
    walls: list[tuple[Point, Point]] = Field(default_factory=list)


class CylinderSpec(_Strict):
    x: Num
    y: Num
    radius: Num | None = Field(None, gt=0)


class StaticObstaclesSpec(_Strict):
    """Either explicit ``positions`` or a ``count`` placed at random without overlap."""

    # lengths bounded by the largest pen: the check that random cylinders fit squares them
    radius: Num = Field(0.03, gt=0, le=MAX_ARENA)
    positions: list[Union[CylinderSpec, Point]] = Field(default_factory=list)
    count: Int = Field(0, ge=0, le=200)
    region: RegionSpec | None = None
    min_gap: Num = Field(0.1, ge=0, le=MAX_ARENA,
                         description="free space kept between random cylinders and other bodies")


def _printable_name(v: str) -> str:
    """A name printed in tables, summaries, traces and figures: the one name rule
    (:func:`~bayesarb.errors.name_problem`), spaces allowed (no command line repeats it)."""
    problem = name_problem(v, spaces=True)
    if problem:
        raise ValueError(problem)
    return v


class MovingObstacleSpec(_Strict):
    name: str | None = None
    motion: str = "wander"
    speed: Num = Field(0.08, ge=0, le=MAX_SPEED)
    count: Int = Field(1, ge=1, le=50)
    start: StartSpec | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    diameter: Num = Field(0.07, gt=0)

    @field_validator("name")
    @classmethod
    def _printable(cls, v: str | None) -> str | None:
        return None if v is None else _printable_name(v)


class GoalSpec(_Strict):
    x: Num
    y: Num
    radius: Num = Field(0.15, gt=0, description="radius of the lit goal area")
    light_height: Num = Field(0.1, ge=0, le=MAX_ARENA)
    intensity: Num = Field(1.0, gt=0, le=1e6)


class RobotSpec(_Strict):
    start: StartSpec
    diameter: Num = Field(0.07, gt=0)
    wheel_distance: Num = Field(0.053, gt=0)
    max_speed: Num = Field(0.12, gt=0, le=MAX_SPEED)


class SensorSpec(_Strict):
    noise: Num | None = Field(None, ge=0, le=1, description="fraction of full scale")
    params: dict[str, Any] = Field(default_factory=dict)


class ControllerSpec(_Strict):
    behavior_network: Path
    bayesian_network: Path | None = None
    engine: str = "exact"
    engine_options: dict[str, Any] = Field(default_factory=dict)
    dynamics: str = "maes"
    perception: str = "khepera"
    perception_params: dict[str, Any] = Field(default_factory=dict)
    parameters: dict[str, Num] = Field(default_factory=dict, description="overrides of the behavior network's")
    behavior_params: dict[str, dict[str, Any]] = Field(
        default_factory=dict, description="constructor parameters per registered behavior name"
    )


class ArmSpec(_Strict):
    """One arm of a scenario's ``arms:`` block: a change of the scenario's controller.

    Unset keys keep the controller's; ``parameters``, ``perception_params``,
    ``engine_options`` and ``behavior_params`` are merged into the controller's (the arm's
    values win). ``bias: false`` runs the arm with β ≡ 0 (as the baseline does).
    """

    description: str = ""
    behavior_network: Path | None = None
    bayesian_network: Path | None = None
    engine: str | None = None
    engine_options: dict[str, Any] = Field(default_factory=dict)
    dynamics: str | None = None
    perception: str | None = None
    perception_params: dict[str, Any] = Field(default_factory=dict)
    parameters: dict[str, Num] = Field(default_factory=dict)
    behavior_params: dict[str, dict[str, Any]] = Field(default_factory=dict)
    bias: Bool = True

    def controller_changes(self, ctrl: "ControllerSpec") -> dict[str, Any]:
        """The fields of ``ctrl`` this arm replaces, with the dictionaries merged."""
        out: dict[str, Any] = {k: getattr(self, k) for k in
                               ("behavior_network", "bayesian_network", "engine", "dynamics", "perception")
                               if getattr(self, k) is not None}
        for k in ("engine_options", "perception_params", "parameters", "behavior_params"):
            if getattr(self, k):
                out[k] = {**getattr(ctrl, k), **getattr(self, k)}
        return out


class ExpectSpec(_Strict):
    """Regression expectations (``expect:``); the pytest plugin checks them."""

    seeds: list[Annotated[Int, Field(ge=0, le=MAX_SEED)]] | None = Field(None, min_length=1, max_length=1000)
    trials: Int | None = Field(None, ge=1)
    seed: Int | None = Field(None, ge=0, le=MAX_SEED)
    arm: str = Field("proposed", min_length=1, description="any registered or scenario-defined arm")
    outcome: Literal["success", "collision", "timeout"] | None = None
    min_success_rate: Num | None = Field(None, ge=0, le=1)
    min_margin: Num | None = Field(None, ge=-1, le=1, description="arm minus margin_over success rate")
    margin_over: str = Field("baseline", min_length=1, description="the arm min_margin is measured against")
    max_collisions: Int | None = Field(None, ge=0)
    max_time_to_goal_s: Num | None = Field(None, gt=0)
    behaviors_present: list[str] = Field(default_factory=list)
    behaviors_absent: list[str] = Field(default_factory=list)


class Scenario(_Strict):
    name: str = "scenario"
    description: str = ""
    world: str = "kinematic"
    seed: Int = Field(0, ge=0, le=MAX_SEED, description="seeds are non-negative integers")
    arena: ArenaSpec = Field(default_factory=ArenaSpec)
    static_obstacles: StaticObstaclesSpec = Field(default_factory=StaticObstaclesSpec)
    moving_obstacles: list[MovingObstacleSpec] = Field(default_factory=list)
    goal: GoalSpec
    robot: RobotSpec
    noise: Num = Field(0.05, ge=0, le=1, description="default sensor noise, fraction of full scale")
    sensors: dict[str, SensorSpec] = Field(default_factory=dict)
    time_limit: Num = Field(60.0, gt=0)
    control_step: Num = Field(0.1, gt=0, le=1)
    physics_step: Num | None = Field(None, gt=0, description="pybullet only; default control_step / 10")
    controller: ControllerSpec
    arms: dict[str, ArmSpec] = Field(default_factory=dict, description="arms defined by this scenario")
    expect: ExpectSpec | None = None
    source: Path | None = Field(None, exclude=True)

    @field_validator("name")
    @classmethod
    def _printable(cls, v: str) -> str:
        return _printable_name(v)

    @field_validator("world")
    @classmethod
    def _world_name(cls, v: str) -> str:
        if not v:
            raise ValueError("must name a world plugin")
        return v

    def sensor_noise(self, sensor: str) -> float:
        spec = self.sensors.get(sensor)
        return self.noise if spec is None or spec.noise is None else spec.noise

    def with_overrides(self, **changes: Any) -> "Scenario":
        """A copy with top-level or ``controller.*`` fields replaced (``None`` = keep)."""
        top = {k: v for k, v in changes.items() if v is not None and not k.startswith("controller.")}
        ctrl = {k.split(".", 1)[1]: v for k, v in changes.items() if v is not None and k.startswith("controller.")}
        out = self
        if ctrl:
            top["controller"] = self.controller.model_copy(update=ctrl)
        if top:
            out = out.model_copy(update=top)
        return out

    def moving_obstacle_names(self) -> list[str]:
        names: list[str] = []
        for spec in self.moving_obstacles:
            base = spec.name or "obstacle"
            for _ in range(spec.count):
                names.append(base if spec.count == 1 and spec.name else f"{base}{len(names) + 1}")
        return names


def load_scenario(path: str | os.PathLike[str], overrides: Sequence[str] = ()) -> Scenario:
    """Load and check a scenario file; ``overrides`` are ``KEY.PATH=VALUE`` items
    (``--set``, :mod:`bayesarb.overrides`) applied to the document before the checks."""
    doc = load_yaml(path, ScenarioError)
    refuse_other_kind(doc, KIND_SCENARIO, path, ScenarioError)
    if overrides:
        from .overrides import apply_overrides

        doc = apply_overrides(doc, overrides, file=path)
    return scenario_from_dict(doc, file=Path(path))


def scenario_from_dict(doc: Any, file: str | os.PathLike[str] | None = None) -> Scenario:
    """Validate a scenario document; resolve paths relative to ``file``; check geometry."""
    path = Path(file) if file is not None else None
    if doc is None:
        raise ScenarioError("the file is empty; a scenario is a mapping with goal, robot and controller", file=path)
    if not isinstance(doc, Mapping):
        raise ScenarioError(f"a scenario must be a mapping, got {type(doc).__name__}", file=path)
    _check_finite(doc, [], path)
    positions = (doc.get("static_obstacles") or {}).get("positions") if isinstance(
        doc.get("static_obstacles"), Mapping) else None
    if isinstance(positions, list):
        limit("fixed positions").check(len(positions), what="the number of fixed cylinders", file=path,
                                       key_path="static_obstacles.positions")
    walls = doc.get("arena", {}).get("walls") if isinstance(doc.get("arena"), Mapping) else None
    if isinstance(walls, list):
        limit("fixed positions").check(len(walls), what="the number of inner walls", file=path,
                                       key_path="arena.walls")
    try:
        scenario = Scenario.model_validate(dict(doc))
    except ValidationError as exc:
        # a key that is unknown or no string comes first: it often explains the missing ones
        # (a misspelt ``gaol:`` leaves ``goal`` missing)
        err = min(exc.errors(), key=lambda e: not (e.get("type") == "extra_forbidden" or _key_error(e)))
        loc = format_key_path((p for p in err["loc"] if not _is_union_tag(p)), doc)
        more = f" (and {len(exc.errors()) - 1} more problem(s))" if len(exc.errors()) > 1 else ""
        raise ScenarioError(_pydantic_message(err) + more, file=path, key_path=loc) from None
    base = path.parent if path is not None else Path.cwd()
    ctrl = scenario.controller
    updates: dict[str, Any] = {"behavior_network": _resolve(base, ctrl.behavior_network, path, "behavior_network")}
    if ctrl.bayesian_network is not None:
        updates["bayesian_network"] = _resolve(base, ctrl.bayesian_network, path, "bayesian_network")
    arms: dict[str, ArmSpec] = {}
    for name, arm in scenario.arms.items():
        if not _ARM_NAME_RE.match(name):
            raise ScenarioError("an arm name is lowercase letters, digits, '-' and '_'", file=path,
                                key_path=f"arms.{name}")
        files = {k: _resolve(base, getattr(arm, k), path, k, prefix=f"arms.{name}")
                 for k in ("behavior_network", "bayesian_network") if getattr(arm, k) is not None}
        arms[name] = arm.model_copy(update=files)
    scenario = scenario.model_copy(update={"controller": ctrl.model_copy(update=updates), "source": path,
                                           "arms": arms})
    check_timing(scenario)
    check_geometry(scenario)
    return scenario


def _check_finite(doc: Any, key: list[Any], file: Path | None) -> None:
    """Every number anywhere in the document (plugin parameters included) must be finite."""
    stack: list[tuple[Any, list[Any]]] = [(doc, key)]
    while stack:
        value, where = stack.pop()
        if isinstance(value, float) and not math.isfinite(value):
            raise ScenarioError(f"must be a finite number, got {value!r}", file=file, key_path=where)
        if isinstance(value, Mapping):
            stack.extend((v, where + [str(k)]) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, where + [i]) for i, v in enumerate(value))


def check_timing(s: Scenario) -> None:
    """The episode's length in ticks (and physics steps), and the trials of ``expect``,
    within the documented limits."""
    f = s.source
    if s.expect is not None and s.expect.trials is not None:
        limit("trials per command").check(s.expect.trials, what="the number of trials", file=f,
                                          key_path="expect.trials")
    if s.time_limit < s.control_step:  # the episode would still run one whole tick, past the limit
        raise ScenarioError(f"must be at least control_step ({s.control_step:g} s): not one tick fits in "
                            f"{s.time_limit:g} s", file=f, key_path="time_limit")
    ticks = s.time_limit / s.control_step
    limit("ticks per episode").check(
        ticks, what=f"time_limit / control_step ({s.time_limit:g} s / {s.control_step:g} s)", file=f,
        key_path="time_limit")
    if s.physics_step is not None:
        if s.physics_step > s.control_step:
            raise ScenarioError(f"must not exceed control_step ({s.control_step:g} s), got {s.physics_step:g}",
                                file=f, key_path="physics_step")
        limit("physics steps per episode").check(
            s.time_limit / s.physics_step,
            what=f"time_limit / physics_step ({s.time_limit:g} s / {s.physics_step:g} s)", file=f,
            key_path="physics_step")


def _is_union_tag(part: Any) -> bool:
    # pydantic puts the union member's name into loc (e.g. 'PoseSpec', 'tuple[float, float]')
    return isinstance(part, str) and (part[:1].isupper() or "[" in part)


def _key_error(err: Mapping[str, Any]) -> bool:
    """Whether pydantic's error is about a mapping key that is no string."""
    loc = err.get("loc") or ()
    return err.get("type") == "invalid_key" or bool(loc and loc[-1] == "[key]")


def _pydantic_message(err: Mapping[str, Any]) -> str:
    msg = str(err.get("msg", "invalid value"))
    if err.get("type") == "extra_forbidden":
        loc = err.get("loc") or ()
        if tuple(loc) == ("extends",):
            return ("unknown key: a scenario has no extends: (network files do); make a variant with "
                    "--set KEY=VALUE, or a grid of them with a sweep")
        return "unknown key" + (did_you_mean(str(loc[-1]), _known_keys()) if loc else "")
    if msg.startswith("Value error, "):  # our own validators' messages need no pydantic prefix
        msg = msg[len("Value error, "):]
    if err.get("type") == "missing":
        return "required key is missing"
    if _key_error(err):
        key = err.get("input")  # the key as the file has it (loc holds true as 1)
        return f"a key must be a string, got {key!r}{quote_hint(key)}"
    value = err.get("input")
    if isinstance(value, (int, float, str, bool)) or value is None:
        hint = ""
        if isinstance(value, str) and value.lower() in _YAML11_BOOLEANS:
            hint = (f"; unquoted {value} is a string (YAML 1.2): write a number, or true/false where a "
                    "yes/no is meant")
        elif isinstance(value, bool) and err.get("type") in ("int_type", "float_type"):
            hint = "; true/false is not a number"
        return f"{msg} (got {value!r}{hint})"
    return msg


_YAML11_BOOLEANS = frozenset({"yes", "no", "on", "off", "y", "n"})


def _known_keys() -> set[str]:
    """Every key some part of a scenario file accepts (for "did you mean" on a typo)."""
    keys: set[str] = set()
    for model in (Scenario, PoseSpec, RegionSpec, ArenaSpec, CylinderSpec, StaticObstaclesSpec,
                  MovingObstacleSpec, GoalSpec, RobotSpec, SensorSpec, ControllerSpec, ArmSpec, ExpectSpec):
        keys.update(model.model_fields)
    return keys


_ARM_NAME_RE = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")  # the names plugins may register


def _resolve(base: Path, p: Path, file: Path | None, key: str, prefix: str = "controller") -> Path:
    from .resources import resolve_model_path  # a path or a package resource (bayesarb:paper_bn)

    try:
        full = resolve_model_path(p, base, error=ScenarioError)
    except ScenarioError as exc:
        raise ScenarioError(exc.problem, file=file, key_path=f"{prefix}.{key}") from None
    if full.is_dir():
        raise ScenarioError(f"must name a file, but {full} is a directory", file=file, key_path=f"{prefix}.{key}")
    if not full.exists():
        found = "is a symbolic link loop" if symlink_loop(full) else "not found"
        raise ScenarioError(f"referenced file {found}: {full}", file=file, key_path=f"{prefix}.{key}")
    return full.resolve()


# -- geometry -------------------------------------------------------------------------


@dataclass(frozen=True)
class Cylinder:
    name: str
    x: float
    y: float
    radius: float


@dataclass(frozen=True)
class MovingObstacleStart:
    name: str
    motion: str
    speed: float
    x: float
    y: float
    heading: float
    diameter: float
    params: Mapping[str, Any]


@dataclass(frozen=True)
class Layout:
    """Where everything is at the start of an episode drawn from ``seed``."""

    seed: int
    cylinders: tuple[Cylinder, ...]
    robot: tuple[float, float, float]
    moving: tuple[MovingObstacleStart, ...]


def _cylinders_fixed(s: Scenario) -> list[Cylinder]:
    out = []
    for i, pos in enumerate(s.static_obstacles.positions):
        if isinstance(pos, CylinderSpec):
            out.append(Cylinder(f"cylinder{i}", pos.x, pos.y, pos.radius or s.static_obstacles.radius))
        else:
            out.append(Cylinder(f"cylinder{i}", float(pos[0]), float(pos[1]), s.static_obstacles.radius))
    return out


def segment_distance(px: float, py: float, a: Sequence[float], b: Sequence[float]) -> float:
    """Distance from the point (px, py) to the segment from ``a`` to ``b``."""
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    L2 = dx * dx + dy * dy
    t = 0.0 if L2 == 0 else max(0.0, min(1.0, ((px - ax) * dx + (py - ay) * dy) / L2))
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


def _inside_arena(s: Scenario, x: float, y: float, r: float) -> bool:
    return r <= x <= s.arena.width - r and r <= y <= s.arena.height - r


def _clear_of_walls(s: Scenario, x: float, y: float, r: float) -> bool:
    return all(segment_distance(x, y, a, b) >= r for a, b in s.arena.walls)


def check_geometry(s: Scenario) -> None:
    """Catch geometric nonsense before a run (raises :class:`ScenarioError`)."""
    f = s.source
    if s.robot.wheel_distance > s.robot.diameter:  # the wheels are under the body
        raise ScenarioError(f"the wheels ({s.robot.wheel_distance} m apart) do not fit under the body "
                            f"(robot.diameter {s.robot.diameter} m)", file=f, key_path=["robot", "wheel_distance"])
    for i, (a, b) in enumerate(s.arena.walls):
        for j, (x, y) in enumerate((a, b)):
            if not (0 <= x <= s.arena.width and 0 <= y <= s.arena.height):
                raise ScenarioError(f"wall end ({x}, {y}) lies outside the arena", file=f,
                                    key_path=["arena", "walls", i, j])
        if tuple(a) == tuple(b):
            raise ScenarioError(f"the wall starts and ends at ({a[0]}, {a[1]}): it has no length", file=f,
                                key_path=["arena", "walls", i])
    fixed = _cylinders_fixed(s)
    for i, c in enumerate(fixed):
        if not _inside_arena(s, c.x, c.y, c.radius):
            raise ScenarioError(
                f"cylinder at ({c.x}, {c.y}) with radius {c.radius} lies outside the "
                f"{s.arena.width} x {s.arena.height} m arena", file=f, key_path=["static_obstacles", "positions", i])
        for j, d in enumerate(fixed[:i]):
            if math.hypot(c.x - d.x, c.y - d.y) < c.radius + d.radius:
                raise ScenarioError(f"cylinder overlaps cylinder {j}", file=f,
                                    key_path=["static_obstacles", "positions", i])
    g = s.goal
    if not (0 <= g.x <= s.arena.width and 0 <= g.y <= s.arena.height):
        raise ScenarioError(f"goal ({g.x}, {g.y}) lies outside the arena", file=f, key_path="goal")
    for c in fixed:
        if math.hypot(g.x - c.x, g.y - c.y) < c.radius:
            raise ScenarioError(f"the goal light ({g.x}, {g.y}) lies inside static obstacle {c.name} "
                                f"at ({c.x}, {c.y}), radius {c.radius} m: the goal cannot be reached",
                                file=f, key_path="goal")
    r = s.robot.diameter / 2
    _check_start(s, s.robot.start, r, fixed, ["robot", "start"])
    start = s.robot.start
    if isinstance(start, PoseSpec) and math.hypot(start.x - g.x, start.y - g.y) < g.radius:
        raise ScenarioError(f"start ({start.x}, {start.y}) lies inside the goal area (radius {g.radius} m around "
                            f"({g.x}, {g.y})): every episode would end in success at once", file=f,
                            key_path=["robot", "start"])
    if isinstance(start, RegionSpec) and all(
            math.hypot(x - g.x, y - g.y) < g.radius for x in start.x for y in start.y):
        raise ScenarioError(f"the start region x={list(start.x)}, y={list(start.y)} lies inside the goal area "
                            f"(radius {g.radius} m around ({g.x}, {g.y})): every episode would end in success "
                            "at once", file=f, key_path=["robot", "start"])
    # fixed poses of the robot and of moving obstacles must not overlap one another
    bodies: list[tuple[str, float, float, float, list[Any]]] = []
    if isinstance(start, PoseSpec):
        bodies.append(("the robot's start", start.x, start.y, r, ["robot", "start"]))
    for i, m in enumerate(s.moving_obstacles):
        key = ["moving_obstacles", i, "start"]
        if m.start is not None:
            if isinstance(m.start, PoseSpec) and m.count > 1:
                raise ScenarioError("a fixed start pose needs count: 1", file=f, key_path=key)
            _check_start(s, m.start, m.diameter / 2, fixed, key)
        if isinstance(m.start, PoseSpec):
            for what, x, y, rb, _ in bodies:
                if math.hypot(m.start.x - x, m.start.y - y) < m.diameter / 2 + rb:
                    raise ScenarioError(f"start ({m.start.x}, {m.start.y}) overlaps {what} ({x}, {y}): the "
                                        "bodies would collide before the first tick", file=f, key_path=key)
            bodies.append((f"the start of moving_obstacles[{i}]", m.start.x, m.start.y, m.diameter / 2, key))
    region = s.static_obstacles.region
    if region is not None and (region.x[0] < 0 or region.y[0] < 0 or region.x[1] > s.arena.width
                               or region.y[1] > s.arena.height):
        raise ScenarioError(f"region x={list(region.x)}, y={list(region.y)} reaches outside the "
                            f"{s.arena.width} x {s.arena.height} m arena", file=f, key_path="static_obstacles.region")
    if s.static_obstacles.count:
        free = s.arena.width * s.arena.height
        need = s.static_obstacles.count * math.pi * (s.static_obstacles.radius + s.static_obstacles.min_gap / 2) ** 2
        if need > 0.5 * free:
            raise ScenarioError(
                f"{s.static_obstacles.count} cylinders of radius {s.static_obstacles.radius} m with a "
                f"{s.static_obstacles.min_gap} m gap do not fit in the arena", file=f,
                key_path="static_obstacles.count")
    # a layout must exist for the scenario's own seed; this catches crowded scenarios
    sample_layout(s, s.seed)


def _check_start(s: Scenario, start: PoseSpec | RegionSpec, r: float, fixed: list[Cylinder], key: list[Any]) -> None:
    f = s.source
    if isinstance(start, PoseSpec):
        if not _inside_arena(s, start.x, start.y, r):
            raise ScenarioError(f"start ({start.x}, {start.y}) puts the body (radius {r} m) outside the arena",
                                file=f, key_path=key)
        for c in fixed:
            if math.hypot(start.x - c.x, start.y - c.y) < r + c.radius:
                raise ScenarioError(f"start ({start.x}, {start.y}) is inside static obstacle {c.name}",
                                    file=f, key_path=key)
        if not _clear_of_walls(s, start.x, start.y, r):
            raise ScenarioError(f"start ({start.x}, {start.y}) overlaps an inner wall", file=f, key_path=key)
    else:
        if start.x[0] < 0 or start.y[0] < 0 or start.x[1] > s.arena.width or start.y[1] > s.arena.height:
            raise ScenarioError(f"start region x={list(start.x)}, y={list(start.y)} reaches outside the arena",
                                file=f, key_path=key)


class _Placer:
    """Rejection sampling of non-overlapping discs, seeded."""

    def __init__(self, s: Scenario, rng: np.random.Generator, seed: int = 0) -> None:
        self.s = s
        self.seed = seed
        self.rng = rng
        self.discs: list[tuple[float, float, float]] = []

    def fits(self, x: float, y: float, r: float, gap: float) -> bool:
        s = self.s
        if not _inside_arena(s, x, y, r + gap / 2) or not _clear_of_walls(s, x, y, r + gap / 2):
            return False
        return all(math.hypot(x - a, y - b) >= r + c + gap for a, b, c in self.discs)

    def place(self, region: RegionSpec | None, r: float, gap: float, what: str,
              key_path: str = "") -> tuple[float, float, float]:
        s = self.s
        xlo, xhi = region.x if region else (0.0, s.arena.width)
        ylo, yhi = region.y if region else (0.0, s.arena.height)
        for _ in range(2000):
            x = float(self.rng.uniform(xlo, xhi))
            y = float(self.rng.uniform(ylo, yhi))
            if self.fits(x, y, r, gap):
                if region is not None and region.heading is not None:
                    h = float(self.rng.uniform(*region.heading))
                else:
                    h = float(self.rng.uniform(-math.pi, math.pi))
                self.discs.append((x, y, r))
                return x, y, h
        raise ScenarioError(f"could not place {what} without overlap after 2000 tries (seed {self.seed}); "
                            "the arena (or the start region) is too crowded", file=s.source, key_path=key_path)


def sample_layout(s: Scenario, seed: int) -> Layout:
    """Draw the episode's layout from ``seed``: the same for every world plugin."""
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0xA11]))
    placer = _Placer(s, rng, int(seed))
    cylinders = _cylinders_fixed(s)
    placer.discs.extend((c.x, c.y, c.radius) for c in cylinders)
    # the goal area is kept free of random cylinders so that success stays possible
    placer.discs.append((s.goal.x, s.goal.y, min(s.goal.radius, 0.1)))
    # moving obstacles with a fixed start hold their place before anything is drawn, so a
    # random robot start (or cylinder) cannot land on one
    placer.discs.extend((spec.start.x, spec.start.y, spec.diameter / 2) for spec in s.moving_obstacles
                        if isinstance(spec.start, PoseSpec) for _ in range(spec.count))
    r_robot = s.robot.diameter / 2
    if isinstance(s.robot.start, PoseSpec):
        robot = (s.robot.start.x, s.robot.start.y, s.robot.start.heading)
        placer.discs.append((robot[0], robot[1], r_robot))
    else:
        robot = placer.place(s.robot.start, r_robot, 0.05, "the robot's start", "robot.start")
    moving: list[MovingObstacleStart] = []
    names = iter(s.moving_obstacle_names())
    for i, spec in enumerate(s.moving_obstacles):
        for _ in range(spec.count):
            name = next(names)
            if isinstance(spec.start, PoseSpec):
                pose = (spec.start.x, spec.start.y, spec.start.heading)
            else:
                region = spec.start if isinstance(spec.start, RegionSpec) else None
                pose = placer.place(region, spec.diameter / 2, 0.1, f"moving obstacle {name}",
                                    f"moving_obstacles[{i}].start")
            moving.append(MovingObstacleStart(name, spec.motion, spec.speed, *pose, spec.diameter, dict(spec.params)))
    for k in range(s.static_obstacles.count):
        x, y, _ = placer.place(s.static_obstacles.region, s.static_obstacles.radius, s.static_obstacles.min_gap,
                               f"random cylinder {k}", "static_obstacles.count")
        cylinders.append(Cylinder(f"cylinder{len(cylinders)}", x, y, s.static_obstacles.radius))
    return Layout(int(seed), tuple(cylinders), robot, tuple(moving))
