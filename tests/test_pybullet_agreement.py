"""The pybullet world passes ``check_world`` and agrees with the kinematic world.

Stated tolerances (docs/pybullet.md):

* ray distances for the same poses: 1e-6 m (walls and discs are solved to round-off;
  inner walls are 2 mm boxes, not used here), so noiseless IR readings agree within
  0.05 of 1023;
* light: the same model, so readings agree to round-off;
* trajectories under the same commands: 1e-9 m until the first contact of any body; that
  contact is the same event at the same control step, with the bodies within 0.5 mm.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesarb.interfaces import MotorCommand
from bayesarb.plugins import get_host
from bayesarb.scenario import load_scenario

pytest.importorskip("pybullet")

from bayesarb_pybullet.world import PybulletWorld  # noqa: E402


def _need(kind: str, *names: str) -> None:
    have = get_host().names(kind)
    missing = [n for n in names if n not in have]
    if missing:
        pytest.skip(f"{kind} {', '.join(missing)} not registered (the kinematic world / Khepera kit is not installed)")


def test_check_world_passes() -> None:
    try:
        from bayesarb.testing import check_world
        from bayesarb.testing.world import arena_scenario
    except (ImportError, AttributeError) as exc:
        pytest.skip(f"bayesarb.testing.check_world is not available: {exc}")
    _need("motion", "wander", "still")
    check_world(PybulletWorld, arena_scenario())
    # and with a coarse physics step (one physics step per control step)
    check_world(PybulletWorld, arena_scenario(physics_step=0.1), seeds=(3,))


def _scenario(folder: Path, **doc: Any) -> Any:
    (folder / "bn.yaml").write_text("name: placeholder\n")
    base: dict[str, Any] = {
        "name": "agreement",
        "static_obstacles": {"radius": 0.03, "positions": [[0.3, 0.3], [0.7, 0.35], [0.45, 0.7], [0.8, 0.8]]},
        "moving_obstacles": [
            {"name": "parked", "motion": "still", "speed": 0.0, "start": {"x": 0.6, "y": 0.55, "heading": 0.3}},
            {"name": "other", "motion": "still", "speed": 0.0, "start": {"x": 0.2, "y": 0.8, "heading": 2.0}},
        ],
        "goal": {"x": 0.9, "y": 0.9, "radius": 0.12, "light_height": 0.1},
        "robot": {"start": {"x": 0.5, "y": 0.5, "heading": 0.0}},
        "time_limit": 600,
        "controller": {"behavior_network": "bn.yaml"},
    }
    base.update(doc)
    path = folder / "agreement.yaml"
    path.write_text(yaml.safe_dump(base))
    return load_scenario(path)


@pytest.fixture(scope="module")
def both(tmp_path_factory: pytest.TempPathFactory) -> Any:
    _need("world", "kinematic")
    _need("motion", "still")
    s = _scenario(tmp_path_factory.mktemp("agree"))
    kinematic = get_host().get("world", "kinematic").factory(s)
    bullet = PybulletWorld(s)
    yield kinematic, bullet
    bullet.close()
    kinematic.close()


def _free(s: Any, x: float, y: float) -> bool:
    r = 0.035
    if not (r <= x <= 1 - r and r <= y <= 1 - r):
        return False
    discs = [(0.3, 0.3, 0.03), (0.7, 0.35, 0.03), (0.45, 0.7, 0.03), (0.8, 0.8, 0.03), (0.6, 0.55, 0.035),
             (0.2, 0.8, 0.035)]
    return all(math.hypot(x - cx, y - cy) >= r + cr for cx, cy, cr in discs)


@settings(max_examples=60)
@given(st.floats(0.035, 0.965), st.floats(0.035, 0.965), st.floats(-math.pi, math.pi))
def test_same_pose_same_rays_and_light(both: Any, x: float, y: float, heading: float) -> None:
    kinematic, bullet = both
    if not _free(None, x, y):
        return
    for w in both:
        w.set_robot_pose(x, y, heading)
    # the IR geometry of the kit: 16 rays from the rim, plus a fan of long rays
    ang = heading + np.radians(np.repeat([90.0, 45.0, 10.0, -10.0, -45.0, -90.0, 160.0, -160.0], 2)
                               + np.tile([-7.5, 7.5], 8))
    rim = np.stack([x + 0.035 * np.cos(ang), y + 0.035 * np.sin(ang)], axis=1)
    for max_range in (0.05, 0.6):
        dk = kinematic.ray_distances(rim, ang, max_range)
        db = bullet.ray_distances(rim, ang, max_range)
        finite = np.isfinite(dk)
        # a hit just at max_range may fall either side of it
        edge = np.abs(np.where(finite, dk, db) - max_range) < 1e-6
        assert np.array_equal(finite | edge, np.isfinite(db) | edge)
        np.testing.assert_allclose(db[finite & ~edge], dk[finite & ~edge], atol=1e-6, rtol=0)
    # a wanderer's view: walls and cylinders only
    dk = kinematic.ray_distances(rim, ang, 0.6, exclude="parked", include_robots=False)
    db = bullet.ray_distances(rim, ang, 0.6, exclude="parked", include_robots=False)
    np.testing.assert_allclose(db, dk, atol=1e-6, rtol=0)
    np.testing.assert_allclose(bullet.light_intensity(rim, ang), kinematic.light_intensity(rim, ang),
                               atol=1e-12, rtol=0)
    host = get_host()
    if "ir" in host.names("sensor") and "light" in host.names("sensor"):
        rng = np.random.default_rng(0)
        for name, tol in (("ir", 0.05), ("light", 1e-9)):
            sensor = host.get("sensor", name).factory(noise=0.0)
            np.testing.assert_allclose(sensor.read(bullet, rng), sensor.read(kinematic, rng), atol=tol, rtol=0)


@pytest.mark.parametrize("seed", [0, 4, 6, 7])
def test_same_commands_same_trajectory_until_the_first_contact(seed: int) -> None:
    _need("world", "kinematic")
    _need("motion", "wander")
    s = load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "paper.yaml")
    kinematic = get_host().get("world", "kinematic").factory(s)
    with PybulletWorld(s) as bullet:
        obs = [kinematic.reset(seed), bullet.reset(seed)]
        assert obs[0] == obs[1], "both worlds start from sample_layout"
        rng = np.random.default_rng(seed)
        for tick in range(600):
            cmd = MotorCommand(*rng.uniform(-0.05, 0.12, 2))
            (ok, ek), (ob, eb) = kinematic.step(cmd), bullet.step(cmd)
            gaps = [math.hypot(ok.robot.x - ob.robot.x, ok.robot.y - ob.robot.y)]
            gaps += [math.hypot(ok.obstacles[n].x - ob.obstacles[n].x, ok.obstacles[n].y - ob.obstacles[n].y)
                     for n in ok.obstacles]
            if ek or eb:
                break
            assert max(gaps) <= 1e-9, f"tick {tick}: trajectories differ by {max(gaps):.3g} m before any contact"
        else:
            pytest.skip("no contact in 60 s")
        assert [(e.kind, e.body, e.other) for e in eb] == [(e.kind, e.body, e.other) for e in ek]
        assert max(gaps) <= 5e-4
        assert ob.done == ok.done
    kinematic.close()
