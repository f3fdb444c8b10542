"""Where the arm puts the mover down: the scene world's goal point, or the goal region's nearest feasible point.

For a relation on the table the place point is the scene world's L-infinity-nearest point of the goal region
(:func:`nesyctl.scenes.predicates.goal_point`), aimed ``PLACE_INSET_PX`` inside it. The arm needs room the
board does not: the fingers close along x, so no other object's centre may lie in the box of half-extents
``FINGER_CLEARANCE_M`` around the place point, and the mover must rest inside the workspace. When that point
is not free, the place point is the nearest point (L-infinity from the mover, then Euclidean) of a 5 px grid
that lies at least ``PLACE_INSET_PX`` inside the goal region and is free. ``on`` places the mover over the
centroid of the target's footprint (its centre, except the moon's: 5.5 mm to the near side, on the crescent
rather than over its hollow; measured: stacks on moons failed 5 times in 200 from their centre), a point
that must be free of every other object. ``None``: no feasible point.

For example, ``next_to`` with the target 60 px to the right of the mover: the scene's point (90 px from the
target, on the line between them) has the target inside the fingers' box, so the mover goes to the nearest
free point of the 90 px disc, above or below the target.
"""

from __future__ import annotations

import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.shapes import footprint_centroid
from nesyctl.arm.table import from_board
from nesyctl.scenes import constants as scene
from nesyctl.scenes import predicates as scene_predicates
from nesyctl.scenes.program import STACK

GRID_PX = 5.0
EDGE_PX = scene.OBJECT_RADIUS_PX  # a placed object's centre stays this far inside the workspace
CLEARANCE_PX = np.array(c.FINGER_CLEARANCE_M) * c.PX_PER_M
_AXIS = np.arange(EDGE_PX, scene.WORKSPACE_SIZE - EDGE_PX + 1e-9, GRID_PX)
_GRID = np.stack(np.meshgrid(_AXIS, _AXIS, indexing="xy"), axis=-1).reshape(-1, 2)


def free(points: np.ndarray, others: np.ndarray) -> np.ndarray:
    """(m, 2) candidate points, (k, 2) other objects' centres -> (m,) whether no other lies in the box."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    others = np.asarray(others, dtype=np.float64).reshape(-1, 2)
    if len(others) == 0:
        return np.ones(len(points), dtype=bool)
    gap = np.abs(points[:, None, :] - others[None, :, :])  # (m, k, 2)
    blocked = np.all(gap < CLEARANCE_PX, axis=2)
    return ~np.any(blocked, axis=1)


def inside(points: np.ndarray) -> np.ndarray:
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    return np.all((points >= EDGE_PX - 1e-9) & (points <= scene.WORKSPACE_SIZE - EDGE_PX + 1e-9), axis=1)


def place_point(relation: str, mover: np.ndarray, anchor: np.ndarray, others: np.ndarray,
                target_shape: str | None = None) -> np.ndarray | None:
    """The (x, y) board px where the mover goes for ``relation`` (module docstring), or None.

    ``mover``: its (x, y) now; ``anchor``: the step's anchor (x, y); ``others``: every other object's (x, y)
    except, for ``on``, the target; ``target_shape``: the target's shape (needed for ``on``)."""
    mover, anchor = np.asarray(mover, dtype=np.float64)[:2], np.asarray(anchor, dtype=np.float64)[:2]
    if relation == STACK:
        if target_shape is None:
            raise ValueError("place_point: an `on` step needs target_shape, the shape it stacks on")
        point = anchor + footprint_centroid(target_shape) * c.PX_PER_M
        return point if free(point, others)[0] and inside(point)[0] else None
    first = scene_predicates.goal_point(relation, mover, anchor, inset=c.PLACE_INSET_PX)
    if free(first, others)[0] and inside(first)[0] and _deep_enough(relation, first, anchor):
        return first
    candidates = _GRID[free(_GRID, others) & _inset_inside(relation, _GRID, anchor)]
    if len(candidates) == 0:
        return None
    far = np.max(np.abs(candidates - mover), axis=1)
    near = np.linalg.norm(candidates - mover, axis=1)
    return candidates[np.lexsort((near, far))[0]].copy()


def step_place(relation: str, board: np.ndarray, mover: int, target: int | None, anchor: np.ndarray,
               target_shape: str | None = None) -> np.ndarray | None:
    """A step's place point as the arm aims at it: table (x, y, z) in metres, or None (no feasible point).

    ``board``: every object's (x, y, z) in board px; ``mover`` / ``target``: the step's indices into it; the
    height is the target's top for ``on``, else half an object's height (resting on the table)."""
    keep = [k for k in range(len(board)) if k != mover and not (relation == STACK and k == target)]
    point = place_point(relation, board[mover], anchor, board[keep, :2], target_shape)
    if point is None:
        return None
    height = board[target, 2] / c.PX_PER_M + c.OBJECT_HEIGHT_M if relation == STACK else c.OBJECT_HEIGHT_M / 2
    return np.append(from_board(point), height)


def _deep_enough(relation: str, point: np.ndarray, anchor: np.ndarray) -> bool:
    return scene_predicates.depth(relation, point, anchor) >= c.PLACE_INSET_PX - 1e-6


def _inset_inside(relation: str, points: np.ndarray, anchor: np.ndarray) -> np.ndarray:
    """(m,) whether each point lies ``PLACE_INSET_PX`` inside the goal region: there the scene world's
    nearest goal point (aimed that far inside) is the point itself."""
    index = np.full(len(points), scene_predicates.relation_index(relation))
    nearest = scene_predicates.goal_points(index, points, np.broadcast_to(anchor, points.shape), c.PLACE_INSET_PX)
    return np.max(np.abs(nearest - points), axis=1) < 1e-6
