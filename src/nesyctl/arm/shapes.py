"""The scene world's four shapes as prisms the gripper can hold: outlines, visual meshes, collision pieces.

Every outline is drawn as the board draws it (:mod:`nesyctl.scenes.rendering`), in board axes (u to the right,
v down, metres, centred on the object's reference point), then turned into the body's frame (world axes: x is
the far side, y the left), so the top camera shows the board's picture. Each shape is a prism
``OBJECT_HEIGHT_M`` tall:

* cube: a box (its visual is the collision box);
* pentagon: a convex mesh of its 5 corners (MuJoCo collides with a mesh's convex hull, which is the mesh);
* star: the visual mesh is the real 10-corner outline; it collides as the hull of its 5 tips, a pentagon;
* moon: a disc with a bite taken out, opening to the far side; the visual mesh is the crescent, and it
  collides as the convex quads of the crescent's strip (one mesh each), so the hollow stays hollow.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nesyctl.arm import constants as c

RADIUS_M = c.OBJECT_SIZE_M / 2  # the board draws shapes in a circle of 25 px = 1.25 cm
CUBE_HALF_M = RADIUS_M * 0.85  # the board's square is 0.85 of the radius
STAR_INNER = 0.45  # the board's star: inner corners at 0.45 of the radius
MOON_BITE_CENTRE = (0.0, -0.55)  # a disc of radius 0.9 r taken out above the centre: the crescent opens to the
#                                  far side (the board's bite is at (0.55 r, -0.15 r), to the right), so the
#                                  fingers, closing left-right, meet its outer arc on both sides
MOON_BITE_RADIUS = 0.9
MOON_PIECES = 8  # convex quads along the crescent


@dataclass(frozen=True)
class Prism:
    """One shape: a visual mesh (or None: a box), and its collision pieces (meshes' outlines or a box)."""

    visual: np.ndarray | None  # (k, 2) outline in the body frame, counter-clockwise seen from above
    visual_faces: list[tuple[int, int, int]] | None
    pieces: list[np.ndarray]  # convex (k, 2) outlines, body frame
    box_half: float | None = None  # the cube


def _to_body(outline_uv: np.ndarray) -> np.ndarray:
    """Board axes (u right, v down) -> body frame (x far = -v, y left = -u)."""
    u, v = outline_uv[:, 0], outline_uv[:, 1]
    return np.stack([-v, -u], axis=1)


def _polygon(points: int, inner: float | None = None) -> np.ndarray:
    count = points * (2 if inner else 1)
    rows = []
    for k in range(count):
        angle = -math.pi / 2 + k * 2 * math.pi / count  # the first corner points up, as the board draws it
        r = RADIUS_M if inner is None or k % 2 == 0 else RADIUS_M * inner
        rows.append((r * math.cos(angle), r * math.sin(angle)))
    return np.array(rows)


def _counter_clockwise(outline: np.ndarray) -> np.ndarray:
    x, y = outline[:, 0], outline[:, 1]
    area = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    return outline if area > 0 else outline[::-1].copy()


def _moon_arcs(samples: int) -> tuple[np.ndarray, np.ndarray]:
    """The crescent's outer and inner arcs (board axes), horn to horn, ``samples`` points each."""
    r = RADIUS_M
    centre = np.array(MOON_BITE_CENTRE) * r
    bite = MOON_BITE_RADIUS * r
    # the horns: where the two circles meet
    distance = float(np.linalg.norm(centre))
    along = (r**2 - bite**2 + distance**2) / (2 * distance)
    across = math.sqrt(r**2 - along**2)
    axis = centre / distance
    normal = np.array([-axis[1], axis[0]])
    horns = [axis * along + normal * across, axis * along - normal * across]
    outer_angles = [math.atan2(h[1], h[0]) for h in horns]
    inner_angles = [math.atan2(h[1] - centre[1], h[0] - centre[0]) for h in horns]
    # the outer arc goes the long way round (away from the bite), the inner one the short way
    start, end = outer_angles
    if (end - start) % (2 * math.pi) < math.pi:
        start, end = end, start
        inner_angles = inner_angles[::-1]
    sweep = (end - start) % (2 * math.pi)
    outer_t = start + np.linspace(0.0, sweep, samples)
    inner_start, inner_end = inner_angles
    inner_sweep = (inner_end - inner_start) % (2 * math.pi)
    if inner_sweep > math.pi:
        inner_sweep -= 2 * math.pi
    inner_t = inner_start + np.linspace(0.0, inner_sweep, samples)
    outer = np.stack([r * np.cos(outer_t), r * np.sin(outer_t)], axis=1)
    inner = np.stack([centre[0] + bite * np.cos(inner_t), centre[1] + bite * np.sin(inner_t)], axis=1)
    return outer, inner


def _fan(count: int) -> list[tuple[int, int, int]]:
    """Triangles of a prism whose outline (``count`` corners, ccw) is star-shaped about its centre: vertex 0 and
    1 are the top and bottom centres, then the top outline, then the bottom outline."""
    top, bottom = 2, 2 + count
    faces = []
    for k in range(count):
        n = (k + 1) % count
        faces += [(0, top + k, top + n), (1, bottom + n, bottom + k),
                  (top + k, bottom + k, bottom + n), (top + k, bottom + n, top + n)]
    return faces


def _strip(count: int) -> list[tuple[int, int, int]]:
    """Triangles of a prism over a strip: outer points 0..count-1, inner points count..2count-1 (top), then the
    same at the bottom; the outline runs outer forwards, inner backwards."""
    ring = [*range(count), *range(2 * count - 1, count - 1, -1)]  # closed outline, top layer
    shift = 2 * count
    faces = []
    for k in range(count - 1):
        o0, o1, i0, i1 = k, k + 1, count + k, count + k + 1
        faces += [(o0, o1, i1), (o0, i1, i0)]
        faces += [(shift + o0, shift + i1, shift + o1), (shift + o0, shift + i0, shift + i1)]
    for k in range(len(ring)):
        a, b = ring[k], ring[(k + 1) % len(ring)]
        faces += [(a, shift + a, shift + b), (a, shift + b, b)]
    return faces


def prism(shape: str) -> Prism:
    if shape == "cube":
        return Prism(None, None, [], box_half=CUBE_HALF_M)
    if shape == "pentagon":
        outline = _counter_clockwise(_to_body(_polygon(5)))
        return Prism(None, None, [outline])
    if shape == "star":
        outline = _counter_clockwise(_to_body(_polygon(5, inner=STAR_INNER)))
        tips = outline[np.linalg.norm(outline, axis=1) > RADIUS_M * (1 + STAR_INNER) / 2]
        return Prism(outline, _fan(len(outline)), [tips])
    if shape == "moon":
        outer, inner = _moon_arcs(MOON_PIECES + 1)
        outer, inner = _to_body(outer), _to_body(inner)
        ring = np.concatenate([outer, inner[::-1]])
        if _counter_clockwise(ring) is not ring:  # keep the strip's outline counter-clockwise
            outer, inner = outer[::-1].copy(), inner[::-1].copy()
        pieces = [np.array([outer[k], outer[k + 1], inner[k + 1], inner[k]]) for k in range(MOON_PIECES)]
        return Prism(np.concatenate([outer, inner]), _strip(len(outer)), pieces)
    raise KeyError(shape)


def prism_vertices(outline: np.ndarray, centre: bool) -> np.ndarray:
    """(k, 2) outline -> the prism's 3D vertices, top layer then bottom (with the two centres first if asked)."""
    half = c.OBJECT_HEIGHT_M / 2
    top = np.column_stack([outline, np.full(len(outline), half)])
    bottom = np.column_stack([outline, np.full(len(outline), -half)])
    rows = [top, bottom]
    if centre:
        rows = [np.array([[0.0, 0.0, half], [0.0, 0.0, -half]]), *rows]
    return np.concatenate(rows)


def _shoelace(outline: np.ndarray) -> tuple[float, np.ndarray]:
    """Signed area and centroid of a closed outline (the shoelace formula)."""
    x, y = outline[:, 0], outline[:, 1]
    cross = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = 0.5 * float(np.sum(cross))
    return area, np.array([np.sum((x + np.roll(x, -1)) * cross), np.sum((y + np.roll(y, -1)) * cross)]) / (6 * area)


def footprint_area(shape: str) -> float:
    """The area of ``shape``'s footprint, m^2."""
    return abs(_shoelace(footprint(shape))[0])


def footprint_centroid(shape: str) -> np.ndarray:
    """(2,) the centroid of ``shape``'s footprint relative to its reference point, board axes, metres: where an
    object stacked on it rests best (the moon's lies 5.5 mm to the near side, on the crescent; the others' at 0)."""
    return _shoelace(footprint(shape))[1]


def footprint(shape: str) -> np.ndarray:
    """The outline seen from above in board axes (u right, v down), metres: for drawing and perception."""
    if shape == "cube":
        h = CUBE_HALF_M
        return np.array([[-h, -h], [h, -h], [h, h], [-h, h]])
    if shape == "moon":
        outer, inner = _moon_arcs(MOON_PIECES + 1)
        return np.concatenate([outer, inner[::-1]])
    return _polygon(5, inner=STAR_INNER if shape == "star" else None)
