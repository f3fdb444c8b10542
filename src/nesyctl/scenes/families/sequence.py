"""``sequence``: 2-3 steps with different movers, each of any kind (CLIPort-style sequential goals)."""

from __future__ import annotations

import numpy as np

from nesyctl.scenes.families.base import pick, step
from nesyctl.scenes.program import IN_REGION, OBJECT_RELATIONS, REGIONS, SHIFTS, Program, Step
from nesyctl.scenes.scene import Scene

NAME = "sequence"
MIN_OBJECTS = 3
KINDS = ("object", "object", "region", "shift")  # object relations twice as often: they are most of them


def _one(rng: np.random.Generator, scene: Scene, mover: str) -> Step:
    kind = pick(rng, KINDS)[0]
    if kind == "object":
        target = pick(rng, tuple(i for i in scene.ids if i != mover))[0]
        return step(mover, pick(rng, OBJECT_RELATIONS)[0], target)
    if kind == "region":
        return step(mover, IN_REGION, pick(rng, tuple(REGIONS))[0])
    return step(mover, pick(rng, tuple(SHIFTS))[0])


def draw_program(rng: np.random.Generator, scene: Scene) -> Program:
    length = int(rng.integers(2, 4)) if len(scene.ids) >= 3 else 2
    movers = pick(rng, scene.ids, length)
    return Program(steps=tuple(_one(rng, scene, mover) for mover in movers))
