"""Task families of the scene world, one module each (Language-Table's reward modules, CLIPort's sequences).

``sample_task(family, rng, delta_max)`` draws a feasible task of a family; ``FAMILIES`` lists them in the order
of ``nesyctl run --env scene --task all``.
"""

from __future__ import annotations

import numpy as np

from nesyctl.errors import ConfigError
from nesyctl.scenes.families import away_from, next_to, pair, region, sequence, shift
from nesyctl.scenes.families.base import NominalRun, Task, nominal_run, sample_until_feasible

_MODULES = (pair, next_to, away_from, region, shift, sequence)
FAMILIES = tuple(module.NAME for module in _MODULES)
_BY_NAME = {module.NAME: module for module in _MODULES}


def sample_task(family: str, rng: np.random.Generator, delta_max: float, n_objects: int | None = None) -> Task:
    if family not in _BY_NAME:
        raise ConfigError(f"unknown task family {family!r}; choose one of {', '.join(FAMILIES)}")
    module = _BY_NAME[family]
    if n_objects is not None and n_objects < module.MIN_OBJECTS:
        raise ConfigError(f"family {family} needs at least {module.MIN_OBJECTS} objects, got {n_objects}")
    return sample_until_feasible(rng, family, module.MIN_OBJECTS, module.draw_program, delta_max, n_objects)


__all__ = ["FAMILIES", "NominalRun", "Task", "nominal_run", "sample_task"]
