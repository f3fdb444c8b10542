"""``pair``: put one object on a side or diagonal of another (Language-Table block2block_relative_location)."""

from __future__ import annotations

import numpy as np

from nesyctl.scenes.families.base import pick, step
from nesyctl.scenes.program import SIDES, Program
from nesyctl.scenes.scene import Scene

NAME = "pair"
MIN_OBJECTS = 2


def draw_program(rng: np.random.Generator, scene: Scene) -> Program:
    mover, target = pick(rng, scene.ids, 2)
    return Program(steps=(step(mover, pick(rng, tuple(SIDES))[0], target),))
