"""check_world over every installed World plugin, and on broken worlds it must reject."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bayesarb.interfaces import Observation
from bayesarb.plugins import get_host
from bayesarb.testing import check_world
from bayesarb.testing.world import arena_scenario
from bayesarb_kinematic import KinematicWorld


@pytest.mark.parametrize("name", get_host().names("world"))
def test_every_installed_world_passes_check_world(name):
    scenario = arena_scenario(world=name)
    check_world(get_host().get("world", name).factory, scenario, seeds=(0, 1))


class _Jittery(KinematicWorld):
    """Not deterministic: its step depends on a process-wide random source."""

    def step(self, command):
        obs, events = super().step(command)
        self._pos[0] += np.random.default_rng().normal(0, 1e-3, 2)
        return obs, events


class _Ghost(KinematicWorld):
    """Never reports a collision."""

    def step(self, command):
        obs, events = super().step(command)
        return obs, [e for e in events if e.kind != "collision"]


class _Slow(KinematicWorld):
    """Reports time at half speed."""

    def step(self, command):
        obs, events = super().step(command)
        return dataclasses.replace(obs, time=obs.time / 2), events


class _BadKind(KinematicWorld):
    def step(self, command):
        obs, events = super().step(command)
        return obs, [dataclasses.replace(e, kind="bump") if e.kind == "collision" else e for e in events]


class _Misplaced(KinematicWorld):
    """Ignores the seeded layout for the robot's start."""

    def reset(self, seed):
        obs = super().reset(seed)
        self._pos[0] = (0.5, 0.2)
        return Observation(obs.time, self.robot_pose, obs.obstacles, obs.done)


@pytest.mark.parametrize("cls, message", [
    (_Jittery, "different results"),
    (_Ghost, "without a collision event"),
    (_Slow, "time advances by dt"),
    (_BadKind, "unknown event kind 'bump'"),
    (_Misplaced, "sample_layout says"),
])
def test_check_world_rejects_broken_worlds(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_world(cls, arena_scenario(), seeds=(0,))
