"""Shared baseline of the benchmarks: bare physics stepping of the wiping scene."""

from __future__ import annotations

import time

import numpy as np

from bootstrap.sim.bullet import pybullet
from bootstrap.sim.world import World, WorldConfig


def bare_stepping_s(spec, config: WorldConfig, steps: int) -> float:
    """Wall time of ``steps`` bare physics steps with the object pressed on the table."""
    with World(spec, config, np.random.default_rng(0)) as world:
        top = config.table_top_z_m
        world.place_tcp(np.array([*config.wipe_centre_xy_m, top - 25.0 / world.compliance.stiffness_n_m]))
        for _ in range(50):
            pybullet.stepSimulation(physicsClientId=world._client)
        started = time.perf_counter()
        for _ in range(steps):
            pybullet.stepSimulation(physicsClientId=world._client)
        return time.perf_counter() - started
