"""Task families of the arm world, and the nominal run that keeps only tasks the arm can carry out.

``pair``, ``next_to`` and ``region`` draw their programs with the scene world's own family modules
(:mod:`nesyctl.scenes.families`: Language-Table's block2block_relative_location, block2block,
block2absolutelocation); ``stack`` puts one object on another (CLIPort's stacking); ``sequence`` chains 2-3
steps of those four kinds with different movers. A scene has 2-6 objects at least ``START_SEPARATION_M``
apart (3-6 for sequences).

:func:`nominal_run` plays the program as the arm would: each mover goes to its place point
(:mod:`nesyctl.arm.place`). A task is kept only if every step has a place point, no step already holds when it
begins, every mover can be reached by the open fingers where it stands and carries nothing on top of it, a
stack's target rests on the table, and the program succeeds at the end. Its ``optimal_steps`` is a travel
bound: the end effector's L-infinity path (to each mover, then to its place point, up and down) over the 5 cm
bound per step, without the time the fingers take.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.place import CLEARANCE_PX, free, place_point
from nesyctl.arm.predicates import HEIGHT_PX, REST_Z_PX, ArmExecutor
from nesyctl.arm.program import STACK, ArmProgram, ArmStep
from nesyctl.errors import ConfigError
from nesyctl.scenes.families import next_to as scene_next_to
from nesyctl.scenes.families import pair as scene_pair
from nesyctl.scenes.families import region as scene_region
from nesyctl.scenes.program import IN_REGION, REGIONS, SIDES
from nesyctl.scenes.scene import Scene, sample_scene

FAMILIES = ("pair", "next_to", "region", "stack", "sequence")
MIN_OBJECTS = {"pair": 2, "next_to": 2, "region": 2, "stack": 2, "sequence": 3}
MAX_DRAWS = 2000
SEPARATION_PX = c.START_SEPARATION_M * c.PX_PER_M
VERTICAL_PX = 0.06 * c.PX_PER_M  # down to a grasp and back up to the carrying height, about 6 cm each way
STEP_PX = c.MAX_DELTA_M * c.PX_PER_M


@dataclass(frozen=True)
class Task:
    family: str
    scene: Scene  # positions in board px
    program: ArmProgram


@dataclass(frozen=True)
class NominalRun:
    feasible: bool
    optimal_steps: int | None
    end_positions: np.ndarray  # (n, 3) board units
    place_points: tuple[np.ndarray, ...] = ()
    reason: str = ""


def start_positions(scene: Scene) -> np.ndarray:
    """(n, 3) board units: the scene's (x, y) px, resting on the table."""
    return np.column_stack([scene.positions(), np.full(len(scene.objects), REST_Z_PX)])


def others_of(positions: np.ndarray, mover: int, target: int | None = None) -> np.ndarray:
    keep = [k for k in range(len(positions)) if k not in (mover, target)]
    return positions[keep, :2]


def nominal_run(scene: Scene, program: ArmProgram, gripper_px: np.ndarray | None = None) -> NominalRun:
    positions = start_positions(scene)
    executor = ArmExecutor(program, scene.ids)
    executor.reset(positions)
    below: dict[int, int] = {}  # stacked object -> the object it rests on
    hand = np.asarray(gripper_px if gripper_px is not None else (400.0, 900.0), dtype=np.float64)
    travel, points = 0, []
    for index, step in enumerate(program.steps):
        def infeasible(reason: str, index=index, positions=positions) -> NominalRun:
            return NominalRun(False, None, positions, tuple(points), f"step {index + 1}: {reason}")

        if executor.active != index:
            return infeasible("it already holds when it begins")
        mover, target = executor.movers[index], executor.targets[index]
        if mover in below.values():
            return infeasible("something rests on the mover")
        if not free(positions[mover, :2], others_of(positions, mover))[0]:
            return infeasible("the mover is too close to another object for the open fingers")
        stacking = step.relation == STACK
        if stacking and (target in below or target in below.values()):
            return infeasible("a stack's target must rest on the table with nothing on it")
        anchor = executor.anchor(positions, index)
        point = place_point(step.relation, positions[mover], anchor,
                            others_of(positions, mover, target if stacking else None),
                            scene.objects[target].shape if target is not None else None)
        if point is None:
            return infeasible("no free place point in its goal region")
        points.append(point)
        travel += _steps(positions[mover, :2] - hand) + _steps(point - positions[mover, :2]) + 4 * _steps(
            np.array([VERTICAL_PX, 0.0]))
        hand = point
        positions = positions.copy()
        below.pop(mover, None)
        positions[mover] = (*point, positions[target, 2] + HEIGHT_PX if stacking else REST_Z_PX)
        if stacking:
            below[mover] = target
        executor.update(positions)
    if not executor.success(positions):
        return NominalRun(False, None, positions, tuple(points), "a step that must hold at the end no longer does")
    return NominalRun(True, travel, positions, tuple(points))


def _steps(offset_px: np.ndarray) -> int:
    return math.ceil(float(np.max(np.abs(offset_px))) / STEP_PX - 1e-9)


def _pick(rng: np.random.Generator, items, count: int = 1) -> list:
    chosen = rng.choice(len(items), size=count, replace=False)
    return [items[int(i)] for i in chosen]


def _arm(program) -> ArmProgram:
    return ArmProgram.model_validate(program.model_dump())


def _one_step(rng: np.random.Generator, scene: Scene, mover: str) -> ArmStep:
    kind = _pick(rng, ("pair", "next_to", "region", "stack"))[0]
    target = _pick(rng, tuple(i for i in scene.ids if i != mover))[0]
    if kind == "pair":
        return ArmStep(move=mover, relation=_pick(rng, tuple(SIDES))[0], target=target)
    if kind == "region":
        return ArmStep(move=mover, relation=IN_REGION, target=_pick(rng, tuple(REGIONS))[0])
    return ArmStep(move=mover, relation="next_to" if kind == "next_to" else STACK, target=target)


def draw_program(family: str, rng: np.random.Generator, scene: Scene) -> ArmProgram:
    if family == "pair":
        return _arm(scene_pair.draw_program(rng, scene))
    if family == "next_to":
        return _arm(scene_next_to.draw_program(rng, scene))
    if family == "region":
        return _arm(scene_region.draw_program(rng, scene))
    if family == "stack":
        mover, target = _pick(rng, scene.ids, 2)
        return ArmProgram(steps=(ArmStep(move=mover, relation=STACK, target=target),))
    length = int(rng.integers(2, 4))
    movers = _pick(rng, scene.ids, min(length, len(scene.ids)))
    return ArmProgram(steps=tuple(_one_step(rng, scene, mover) for mover in movers))


def sample_task(family: str, rng: np.random.Generator, n_objects: int | None = None) -> Task:
    """A feasible task of ``family``; ``n_objects`` fixed or uniform in [the family's minimum, 6]."""
    if family not in FAMILIES:
        raise ConfigError(f"unknown arm task family {family!r}; choose one of {', '.join(FAMILIES)}")
    low = MIN_OBJECTS[family]
    if n_objects is not None and not low <= n_objects <= c.MAX_OBJECTS:
        raise ConfigError(f"arm family {family} takes {low}-{c.MAX_OBJECTS} objects, got {n_objects}")
    for _ in range(MAX_DRAWS):
        count = n_objects or int(rng.integers(low, c.MAX_OBJECTS + 1))
        scene = sample_scene(rng, count, separation=SEPARATION_PX)
        program = draw_program(family, rng, scene)
        if nominal_run(scene, program).feasible:
            return Task(family, scene, program)
    raise ConfigError(f"no feasible arm {family} task in {MAX_DRAWS} draws with {n_objects} objects")


__all__ = ["CLEARANCE_PX", "FAMILIES", "NominalRun", "Task", "nominal_run", "sample_task", "start_positions"]
