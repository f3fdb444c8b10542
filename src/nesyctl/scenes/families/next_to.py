"""``next_to``: bring one object next to another (Language-Table block2block)."""

from __future__ import annotations

import numpy as np

from nesyctl.scenes.families.base import pick, step
from nesyctl.scenes.program import Program
from nesyctl.scenes.scene import Scene

NAME = "next_to"
MIN_OBJECTS = 2


def draw_program(rng: np.random.Generator, scene: Scene) -> Program:
    mover, target = pick(rng, scene.ids, 2)
    return Program(steps=(step(mover, "next_to", target),))
