"""``away_from``: move one object far from another (Language-Table separate_blocks)."""

from __future__ import annotations

import numpy as np

from nesyctl.scenes.families.base import pick, step
from nesyctl.scenes.program import Program
from nesyctl.scenes.scene import Scene

NAME = "away_from"
MIN_OBJECTS = 2


def draw_program(rng: np.random.Generator, scene: Scene) -> Program:
    mover, target = pick(rng, scene.ids, 2)
    return Program(steps=(step(mover, "away_from", target),))
