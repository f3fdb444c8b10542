"""Run a goal program step by step over the scene's positions and say which steps are done.

A step *begins* when the previous one completes (the first at reset); at that moment its anchor is fixed:
the target object's position is read live at every check, a region's centre is constant, and a shift's anchor
is where the moved object stood when its step began. A step *completes* the first time its predicate holds
while it is the active step; then the next one begins (and may complete at once, if it already holds).

Success of an episode (used by the env and reported per episode):

1. every step completed, in order, within the horizon; and
2. at the end, every step whose moved object and target object are moved by no later step still holds.
   A step whose object a later step moves on has done its part when it completed (CLIPort-style sequencing).

Partial credit is the share of steps completed.
"""

from __future__ import annotations

import numpy as np

from nesyctl.scenes import predicates
from nesyctl.scenes.program import REGIONS, Program, Step, target_kind


class ProgramExecutor:
    """The state of one program's execution over one scene (object order as ``ids``)."""

    def __init__(self, program: Program, ids: tuple[str, ...]) -> None:
        self.program = program
        self.ids = ids
        self.movers = [ids.index(step.move) for step in program.steps]
        self.targets = [ids.index(step.target) if target_kind(step.relation) == "object" else None
                        for step in program.steps]
        self.completed = [False] * len(program.steps)
        self.active = 0
        self.starts: dict[int, np.ndarray] = {}  # step -> where its mover stood when it began (shift anchors)

    def reset(self, positions: np.ndarray) -> None:
        self.completed = [False] * len(self.program.steps)
        self.active = 0
        self.starts = {}
        self._begin(positions)
        self.update(positions)

    @property
    def done(self) -> bool:
        return self.active >= len(self.program.steps)

    @property
    def step(self) -> Step | None:
        return None if self.done else self.program.steps[self.active]

    def anchor(self, positions: np.ndarray, index: int | None = None) -> np.ndarray:
        """The anchor of step ``index`` (default: the active one) at these positions."""
        index = self.active if index is None else index
        step = self.program.steps[index]
        kind = target_kind(step.relation)
        if kind == "object":
            return positions[self.targets[index]].copy()
        if kind == "region":
            return np.array(REGIONS[step.target], dtype=np.float64)
        return self.starts[index].copy()

    def update(self, positions: np.ndarray) -> bool:
        """Complete the active step (and any that follow and already hold); True if one completed."""
        advanced = False
        while not self.done:
            step = self.program.steps[self.active]
            if not predicates.holds(step.relation, positions[self.movers[self.active]], self.anchor(positions)):
                break
            self.completed[self.active] = True
            self.active += 1
            advanced = True
            if not self.done:
                self._begin(positions)
        return advanced

    def _begin(self, positions: np.ndarray) -> None:
        self.starts[self.active] = positions[self.movers[self.active]].copy()

    def must_hold_at_end(self) -> list[bool]:
        """Per step: whether no later step moves its mover or its target object (rule 2 above)."""
        result = []
        for index in range(len(self.program.steps)):
            later = set(self.movers[index + 1:])
            result.append(self.movers[index] not in later and self.targets[index] not in later)
        return result

    def holding(self, positions: np.ndarray) -> list[bool]:
        """Per step: whether its predicate holds now (shift anchors: where their step began)."""
        return [index in self.starts and predicates.holds(
                    step.relation, positions[self.movers[index]], self.anchor(positions, index))
                for index, step in enumerate(self.program.steps)]

    def success(self, positions: np.ndarray) -> bool:
        if not self.done:
            return False
        holding = self.holding(positions)
        return all(hold or not required for hold, required in zip(holding, self.must_hold_at_end(), strict=True))

    def partial_credit(self) -> float:
        return sum(self.completed) / len(self.completed)

    def distance(self, positions: np.ndarray) -> float:
        """L-inf distance of the active step's mover to its goal region (0 when done)."""
        if self.done:
            return 0.0
        step = self.program.steps[self.active]
        return predicates.distance(step.relation, positions[self.movers[self.active]], self.anchor(positions))
