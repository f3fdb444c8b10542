"""``shift``: move an object a little in a direction (Language-Table block2relativelocation)."""

from __future__ import annotations

import numpy as np

from nesyctl.scenes.families.base import pick, step
from nesyctl.scenes.program import SHIFTS, Program
from nesyctl.scenes.scene import Scene

NAME = "shift"
MIN_OBJECTS = 2


def draw_program(rng: np.random.Generator, scene: Scene) -> Program:
    return Program(steps=(step(pick(rng, scene.ids)[0], pick(rng, tuple(SHIFTS))[0]),))
