"""The paper's geometry: relations, goal predicate, distance-to-goal, feasibility and the optimal step bound.

Pure numpy; knows nothing of Gymnasium, PyTorch or language models. A state is
``s = (x_r, y_r, x_b, y_b)`` (paper Eq. 1): red target marker, then blue reference marker, in image
coordinates, so y grows downward and ``above`` means a *smaller* y.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from nesyctl.errors import ConfigError

WORKSPACE_SIZE = 800.0  # C, paper Sec. 4.1
MARGIN_PX = 50.0  # m, paper Sec. 4.1.1
EPSILON = 1e-6  # epsilon of the normalized distance, paper Eq. 30

RELATIONS: tuple[str, ...] = ("right_of", "left_of", "above", "below")  # Omega, paper Eq. 3
NO_RELATION = "none"  # an instruction that states none of the four relations
LABELS: tuple[str, ...] = (*RELATIONS, NO_RELATION)

CANONICAL_INSTRUCTIONS: dict[str, str] = {  # the paper's phrasing, Sec. 4.1.1
    "right_of": "Move the red object to the right of the blue object",
    "left_of": "Move the red object to the left of the blue object",
    "above": "Move the red object above the blue object",
    "below": "Move the red object below the blue object",
}

# For each relation: which coordinate of red moves (0 = x, 1 = y) and in which direction (+1 / -1).
_AXIS = {"right_of": 0, "left_of": 0, "above": 1, "below": 1}
_SIGN = {"right_of": 1.0, "left_of": -1.0, "above": -1.0, "below": 1.0}


class UnknownRelationError(ConfigError):
    """A relation name outside Omega (a ValueError, and a user's mistake the CLI prints as one line)."""


def check_relation(relation: str) -> str:
    if relation not in _AXIS:
        raise UnknownRelationError(f"unknown relation {relation!r}; expected one of {', '.join(RELATIONS)}")
    return relation


def relation_index(relation: str) -> int:
    """idx(T) of paper Eq. 12."""
    return RELATIONS.index(check_relation(relation))


def axis_and_sign(relation: str) -> tuple[int, float]:
    """The coordinate red must move along (0 = x, 1 = y) and the direction (+1 or -1) that helps."""
    check_relation(relation)
    return _AXIS[relation], _SIGN[relation]


def goal_line(state: Sequence[float], relation: str, margin: float = MARGIN_PX) -> float:
    """The coordinate red must reach: x_b + m (right_of), x_b - m (left_of), y_b - m (above), y_b + m (below)."""
    axis, sign = axis_and_sign(relation)
    return float(state[2 + axis]) + sign * margin


def distance_to_goal(state: Sequence[float], relation: str, margin: float = MARGIN_PX) -> float:
    """d(s, T), paper Eq. 29: how far red still is from the goal region along the relevant axis (0 inside)."""
    axis, sign = axis_and_sign(relation)
    return max(0.0, sign * (goal_line(state, relation, margin) - float(state[axis])))


def goal_satisfied(state: Sequence[float], relation: str, margin: float = MARGIN_PX) -> bool:
    """G(s, T), paper Eq. 4, e.g. right_of holds iff x_r >= x_b + m."""
    axis, sign = axis_and_sign(relation)
    return sign * (float(state[axis]) - goal_line(state, relation, margin)) >= 0.0


def normalized_distance(distance: float, initial_distance: float, epsilon: float = EPSILON) -> float:
    """d_bar_t = d(s_t) / (d(s_0) + eps), paper Eq. 30."""
    return float(distance) / (float(initial_distance) + epsilon)


def is_feasible(state: Sequence[float], relation: str, margin: float = MARGIN_PX,
                size: float = WORKSPACE_SIZE) -> bool:
    """Whether the goal region meets the workspace [0, C]^2, i.e. red can reach it at all."""
    line = goal_line(state, relation, margin)
    _, sign = axis_and_sign(relation)
    return line <= size if sign > 0 else line >= 0.0


def optimal_steps(state: Sequence[float], relation: str, delta_max: float, margin: float = MARGIN_PX,
                  size: float = WORKSPACE_SIZE) -> int | None:
    """The fewest steps any action sequence with |dx|, |dy| <= delta_max needs from ``state``; None if infeasible.

    Only one coordinate matters and each step moves it by at most delta_max, so the bound is
    ceil(d(s_0) / delta_max), and 0 when the goal already holds.
    """
    if not is_feasible(state, relation, margin, size):
        return None
    distance = distance_to_goal(state, relation, margin)
    return 0 if distance <= 0.0 else math.ceil(distance / delta_max - 1e-12)


def as_state(red: Sequence[float], blue: Sequence[float]) -> np.ndarray:
    """Pack the two markers into the paper's 4-vector s = (x_r, y_r, x_b, y_b)."""
    return np.array([red[0], red[1], blue[0], blue[1]], dtype=np.float64)
