"""What every task family shares: a task, the nominal run that checks it, and the rejection sampler.

A family draws a scene and a program (Language-Table's reward modules draw blocks and a goal the same way).
:func:`nominal_run` plays the program as the controller would: each step's mover goes straight to its goal
region's nearest point (:func:`nesyctl.scenes.predicates.goal_points`). A task is kept only if that run is
*feasible* - every end position inside the workspace, MIN_GOAL_DEPTH_PX inside its goal region (no sliver of a
region along a wall), and at least MIN_END_SEPARATION_PX from every other
object (objects are carried, so paths may cross, but they may not end on top of one another), no step already
holds when it begins, and the program succeeds at the end. Its optimal bound is the sum of each step's fewest
steps from where the previous step's nominal end left the objects.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nesyctl.errors import ConfigError
from nesyctl.scenes import constants as c
from nesyctl.scenes import predicates
from nesyctl.scenes.executor import ProgramExecutor
from nesyctl.scenes.program import Program, Step
from nesyctl.scenes.scene import Scene, sample_scene, separation_ok

MAX_DRAWS = 2000  # scenes drawn per task before giving up (a family needs a few dozen at most)


@dataclass(frozen=True)
class Task:
    """A scene, its goal program, and the family that drew it."""

    family: str
    scene: Scene
    program: Program


@dataclass(frozen=True)
class NominalRun:
    feasible: bool
    optimal_steps: int | None  # None when infeasible
    end_positions: np.ndarray
    reason: str = ""
    step_distances: tuple[float, ...] = ()  # L-inf px each step's mover travels to its goal region


def nominal_run(scene: Scene, program: Program, delta_max: float) -> NominalRun:
    positions = scene.positions()
    executor = ProgramExecutor(program, scene.ids)
    executor.reset(positions)
    total, distances = 0, []
    for index, step in enumerate(program.steps):
        if executor.active != index:
            return NominalRun(False, None, positions, f"step {index + 1} already holds when it begins")
        mover, anchor = executor.movers[index], executor.anchor(positions, index)
        total += predicates.optimal_steps(step.relation, positions[mover], anchor, delta_max)
        distances.append(predicates.distance(step.relation, positions[mover], anchor))
        end = predicates.goal_point(step.relation, positions[mover], anchor)
        room = predicates.goal_point(step.relation, positions[mover], anchor, inset=c.MIN_GOAL_DEPTH_PX)
        if predicates.depth(step.relation, room, anchor) < c.MIN_GOAL_DEPTH_PX - 1e-6:  # clipped by a wall
            return NominalRun(False, None, positions, f"step {index + 1}: its goal lies outside the workspace, "
                                                      "or only a sliver of it inside")
        positions = positions.copy()
        positions[mover] = end
        if not separation_ok(positions, mover):
            return NominalRun(False, None, positions, f"step {index + 1}: its end overlaps another object")
        executor.update(positions)
    if not executor.success(positions):
        return NominalRun(False, None, positions, "a step that must hold at the end no longer does")
    return NominalRun(True, total, positions, step_distances=tuple(distances))


def sample_until_feasible(rng: np.random.Generator, family: str, min_objects: int,
                          draw_program: Callable[[np.random.Generator, Scene], Program | None],
                          delta_max: float, n_objects: int | None = None) -> Task:
    """Draw (scene, program) pairs until one is feasible; ``n_objects`` fixed or uniform in [min, 8]."""
    for _ in range(MAX_DRAWS):
        count = n_objects or int(rng.integers(min_objects, c.MAX_OBJECTS + 1))
        scene = sample_scene(rng, count)
        program = draw_program(rng, scene)
        if program is not None and nominal_run(scene, program, delta_max).feasible:
            return Task(family, scene, program)
    raise ConfigError(f"no feasible {family} task in {MAX_DRAWS} draws with {n_objects} objects")


def pick(rng: np.random.Generator, items, count: int = 1) -> list:
    chosen = rng.choice(len(items), size=count, replace=False)
    return [items[int(i)] for i in chosen]


def step(move: str, relation: str, target: str | None = None) -> Step:
    return Step(move=move, relation=relation, target=target)


def ceil_steps(distance: float, delta_max: float) -> int:
    return math.ceil(distance / delta_max - 1e-9)
