"""``region``: move an object into one of 9 board regions (Language-Table block2absolutelocation)."""

from __future__ import annotations

import numpy as np

from nesyctl.scenes.families.base import pick, step
from nesyctl.scenes.program import IN_REGION, REGIONS, Program
from nesyctl.scenes.scene import Scene

NAME = "region"
MIN_OBJECTS = 2


def draw_program(rng: np.random.Generator, scene: Scene) -> Program:
    return Program(steps=(step(pick(rng, scene.ids)[0], IN_REGION, pick(rng, tuple(REGIONS))[0]),))
