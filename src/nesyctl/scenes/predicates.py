"""Success predicates of the program relations and the nearest goal point the controller aims for.

Every relation is a goal *region* for the moved object's centre p, relative to an *anchor* a: the target
object's centre (sides, diagonals, next_to, away_from), the region's centre (``in``), or where the object stood
when its step began (shifts). With the thresholds of :mod:`nesyctl.scenes.constants`:

=================  =============================================================  ======================
relation           holds iff                                                      anchor
=================  =============================================================  ======================
right_of ...       the paper's G per axis: x >= a_x + 50 (right) etc.; diagonals  target object
                   need both axes
next_to            |p - a| <= 110                                                 target object
away_from          |p - a| >= 300                                                 target object
in                 |p - a| <= 100                                                 region centre
shift_right ...    x >= a_x + 90 (right) etc.; diagonals 64 on both axes          start of the step
=================  =============================================================  ======================

Moves are bounded per axis (|dx|, |dy| <= delta_max), so the fewest steps to a region is ceil(d_inf / delta_max)
with d_inf the L-infinity distance to it, and moving straight (per-axis clipped) towards the region's
L-infinity-nearest point q achieves it: each step shortens ||q - p||_inf by delta_max. :func:`goal_points`
gives that q (aiming ``OVERSHOOT_PX`` inside the region, so float error never leaves it just outside); the
controller is trained to move towards it.
"""

from __future__ import annotations

import math

import numpy as np

from nesyctl.scenes import constants as c
from nesyctl.scenes.program import IN_REGION, RELATIONS, SHIFTS, SIDES

_INDEX = {relation: i for i, relation in enumerate(RELATIONS)}
_SEARCH_ITERATIONS = 40  # bisection steps for away_from: 800 px / 2^40, far below a px
_EPSILON = 1e-9


def relation_index(relation: str) -> int:
    return _INDEX[relation]


def _direction(relation: str) -> tuple[tuple[int, int], float]:
    if relation in SIDES:
        return SIDES[relation], c.SIDE_MARGIN_PX
    dx, dy = SHIFTS[relation]
    return (dx, dy), (c.SHIFT_DIAGONAL_PX if dx and dy else c.SHIFT_PX)


def _direction_goal(p: np.ndarray, a: np.ndarray, relation: str, inset: float) -> np.ndarray:
    """Per-axis: the nearest point with each constrained axis past a +- margin (+ inset)."""
    (dx, dy), margin = _direction(relation)
    q = p.copy()
    for axis, sign in ((0, dx), (1, dy)):
        if sign > 0:
            q[:, axis] = np.maximum(p[:, axis], a[:, axis] + margin + inset)
        elif sign < 0:
            q[:, axis] = np.minimum(p[:, axis], a[:, axis] - margin - inset)
    return np.clip(q, 0.0, c.WORKSPACE_SIZE)


def _disc_goal(p: np.ndarray, centre: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The L-inf nearest point of the disc (centre, radius) to each p, and the L-inf distance t."""
    u, v = np.abs(centre[:, 0] - p[:, 0]), np.abs(centre[:, 1] - p[:, 1])
    high, low = np.maximum(u, v), np.minimum(u, v)
    one_axis = high - radius >= low  # the square first touches the disc on its far side's face
    root = np.sqrt(np.maximum(0.0, 2 * radius**2 - (high - low) ** 2))
    t = np.where(one_axis, high - radius, (high + low - root) / 2)
    t = np.where(u**2 + v**2 <= radius**2, 0.0, np.maximum(t, 0.0))
    q = np.clip(centre, p - t[:, None], p + t[:, None])
    return q, t


def _outside_disc_goal(p: np.ndarray, centre: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The L-inf nearest point at least ``radius`` from ``centre`` inside the workspace, and its distance."""
    size = c.WORKSPACE_SIZE

    def farthest(t: np.ndarray) -> np.ndarray:
        low = np.clip(p - t[:, None], 0.0, size)
        high = np.clip(p + t[:, None], 0.0, size)
        return np.where(np.abs(low - centre) > np.abs(high - centre), low, high)

    inside = np.linalg.norm(p - centre, axis=1) < radius
    low_t, high_t = np.zeros(len(p)), np.full(len(p), size)
    for _ in range(_SEARCH_ITERATIONS):
        middle = (low_t + high_t) / 2
        far = np.linalg.norm(farthest(middle) - centre, axis=1) >= radius
        high_t, low_t = np.where(far, middle, high_t), np.where(far, low_t, middle)
    t = np.where(inside, high_t, 0.0)
    q = np.where(inside[:, None], farthest(t), p)
    return q, t


def goal_points(relation_index_: np.ndarray, p: np.ndarray, a: np.ndarray,
                inset: float = c.OVERSHOOT_PX) -> np.ndarray:
    """(N,) relation indices, (N, 2) movers, (N, 2) anchors -> (N, 2) L-inf nearest goal points, ``inset`` px
    inside the region (0: on its boundary)."""
    p, a = np.asarray(p, dtype=np.float64).reshape(-1, 2), np.asarray(a, dtype=np.float64).reshape(-1, 2)
    q = p.copy()
    for relation, index in _INDEX.items():
        rows = relation_index_ == index
        if not rows.any():
            continue
        if relation in SIDES or relation in SHIFTS:
            q[rows] = _direction_goal(p[rows], a[rows], relation, inset)
        elif relation == "away_from":
            q[rows] = _outside_disc_goal(p[rows], a[rows], c.AWAY_FROM_MIN_PX + inset)[0]
        else:
            radius = c.NEXT_TO_MAX_PX if relation == "next_to" else c.REGION_RADIUS_PX
            q[rows] = _disc_goal(p[rows], a[rows], radius - inset)[0]
    return q


def goal_point(relation: str, p, a, inset: float = c.OVERSHOOT_PX) -> np.ndarray:
    return goal_points(np.array([_INDEX[relation]]), p, a, inset)[0]


def holds(relation: str, p, a) -> bool:
    """The success predicate of ``relation`` for mover centre p and anchor a (table above)."""
    p, a = np.asarray(p, dtype=np.float64), np.asarray(a, dtype=np.float64)
    if relation in SIDES or relation in SHIFTS:
        (dx, dy), margin = _direction(relation)
        return all(sign == 0 or sign * (p[axis] - a[axis]) >= margin
                   for axis, sign in ((0, dx), (1, dy)))
    distance = float(np.linalg.norm(p - a))
    if relation == "next_to":
        return distance <= c.NEXT_TO_MAX_PX
    if relation == "away_from":
        return distance >= c.AWAY_FROM_MIN_PX
    if relation == IN_REGION:
        return distance <= c.REGION_RADIUS_PX
    raise KeyError(relation)


def depth(relation: str, p, a) -> float:
    """How far inside its goal region p lies, in px (negative outside): the margin a move has for error."""
    p, a = np.asarray(p, dtype=np.float64), np.asarray(a, dtype=np.float64)
    if relation in SIDES or relation in SHIFTS:
        (dx, dy), margin = _direction(relation)
        inside = [sign * (p[axis] - a[axis]) - margin for axis, sign in ((0, dx), (1, dy)) if sign]
        return float(min(inside))
    gap = float(np.linalg.norm(p - a))
    if relation == "away_from":
        return gap - c.AWAY_FROM_MIN_PX
    return (c.NEXT_TO_MAX_PX if relation == "next_to" else c.REGION_RADIUS_PX) - gap


def distance(relation: str, p, a) -> float:
    """The L-inf distance in px from p to the goal region (0 where the relation holds)."""
    p = np.asarray(p, dtype=np.float64).reshape(1, 2)
    a = np.asarray(a, dtype=np.float64).reshape(1, 2)
    if relation in SIDES or relation in SHIFTS:
        return float(np.max(np.abs(_direction_goal(p, a, relation, 0.0) - p)))
    if relation == "away_from":
        return float(_outside_disc_goal(p, a, c.AWAY_FROM_MIN_PX)[1][0])
    radius = c.NEXT_TO_MAX_PX if relation == "next_to" else c.REGION_RADIUS_PX
    return float(_disc_goal(p, a, radius)[1][0])


def optimal_steps(relation: str, p, a, delta_max: float) -> int:
    """The fewest steps of |dx|, |dy| <= delta_max that reach the goal region from p."""
    return math.ceil(distance(relation, p, a) / delta_max - _EPSILON)
