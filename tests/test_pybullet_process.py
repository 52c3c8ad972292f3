"""Process-level promises of the pybullet world: lazy import, a quiet start, no leaks."""

from __future__ import annotations

import gc
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
import yaml

pytest.importorskip("pybullet")

from bayesarb.interfaces import MotorCommand  # noqa: E402
from bayesarb.scenario import load_scenario  # noqa: E402
from bayesarb_pybullet.world import PybulletWorld, _pb  # noqa: E402

BANNER = ("pybullet build time", "argv[0]")


def _scenario_file(folder: Path) -> Path:
    (folder / "bn.yaml").write_text("name: placeholder\n")
    doc = {
        "name": "process",
        "world": "pybullet",
        "static_obstacles": {"count": 4, "radius": 0.03},
        "goal": {"x": 0.9, "y": 0.9},
        "robot": {"start": {"x": [0.1, 0.5], "y": [0.1, 0.5]}},
        "controller": {"behavior_network": "bn.yaml"},
    }
    path = folder / "process.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path


def _python(code: str) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, PYTHONUNBUFFERED="")
    env.pop("BAYESARB_PYBULLET_GUI", None)
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=60, env=env)


def test_plugin_import_and_plugin_host_do_not_import_pybullet() -> None:
    out = _python("""
        import sys
        import bayesarb_pybullet
        assert "pybullet" not in sys.modules, "import bayesarb_pybullet imported pybullet"
        from bayesarb.plugins import get_host
        host = get_host()
        assert "pybullet" in host.names("world"), host.names("world")
        assert "pybullet" not in sys.modules, "loading the plugin host imported pybullet"
        print("lazy")
    """)
    assert out.returncode == 0, out.stderr
    assert out.stdout == "lazy\n"


def test_building_a_world_prints_no_banner(tmp_path: Path) -> None:
    # stdout is a pipe here, so the C library buffers its banner: the case that leaks
    # if the buffers are not flushed before the descriptors are restored
    path = _scenario_file(tmp_path)
    out = _python(f"""
        from bayesarb.scenario import load_scenario
        from bayesarb.plugins import get_host
        from bayesarb.interfaces import MotorCommand
        world = get_host().get("world", "pybullet").factory(load_scenario({str(path)!r}))
        world.step(MotorCommand(0.1, 0.1))
        world.close()
        print("done")
    """)
    assert out.returncode == 0, out.stderr
    assert out.stdout == "done\n"
    assert not any(b in out.stderr for b in BANNER), out.stderr


def _connected() -> list[int]:
    return [i for i in range(64) if _pb.getConnectionInfo(i)["isConnected"]]


def _rss_bytes() -> int:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


@pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="RSS is read from /proc")
def test_many_episodes_do_not_grow_memory_or_clients(tmp_path: Path) -> None:
    scenario = load_scenario(_scenario_file(tmp_path))
    gc.collect()  # worlds other tests dropped must not disconnect during this one
    before = _connected()
    world = PybulletWorld(scenario)
    assert world.client_id not in before and _connected() == sorted([*before, world.client_id])

    def episode(seed: int) -> None:
        world.reset(seed)
        for _ in range(30):
            world.step(MotorCommand(0.12, 0.09))
            world.ray_distances([[0.5, 0.5]] * 16, list(range(16)), 0.05)

    for seed in range(5):  # warm up allocator pools
        episode(seed)
    bodies = _pb.getNumBodies(physicsClientId=world.client_id)

    def window() -> tuple[int, int]:
        gc.collect()
        rss0, objects0 = _rss_bytes(), len(gc.get_objects())
        for seed in range(30):
            episode(seed)
        gc.collect()
        return _rss_bytes() - rss0, len(gc.get_objects()) - objects0

    # the allocator may still take pages in the first window (seen: up to ~6 MB on a new
    # venv); a leak grows in every window, so the second one is the measurement
    window()
    rss_growth, object_growth = window()
    # an episode rebuilds about a dozen bodies: keeping them would cost well over this
    assert _pb.getNumBodies(physicsClientId=world.client_id) == bodies, "reset() rebuilds, it does not add"
    assert rss_growth < 2_000_000, f"RSS grew {rss_growth} bytes over 30 episodes"
    assert object_growth < 500, f"{object_growth} more Python objects after 30 episodes"
    assert _connected() == sorted([*before, world.client_id]), "reset() must reuse its client"
    cid = world.client_id
    world.close()
    assert not _pb.getConnectionInfo(cid)["isConnected"]
    assert _connected() == before


def test_worlds_dropped_or_closed_leave_no_clients(tmp_path: Path) -> None:
    scenario = load_scenario(_scenario_file(tmp_path))
    gc.collect()  # worlds other tests dropped must not disconnect during this one
    before = _connected()
    for _ in range(5):
        with PybulletWorld(scenario) as w:
            w.step(MotorCommand(0.1, 0.1))
    dropped = PybulletWorld(scenario)
    cid = dropped.client_id
    del dropped
    gc.collect()
    assert not _pb.getConnectionInfo(cid)["isConnected"], "__del__ disconnects"
    assert _connected() == before
