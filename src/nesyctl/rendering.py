"""Headless drawing of the workspace into an RGB array (numpy only)."""

from __future__ import annotations

import numpy as np

from nesyctl import relations as rel

RENDER_PX = 400  # output image side; the 800 px workspace is drawn at half scale
MARKER_RADIUS_PX = 14.0  # in workspace px
WHITE, GRID = (255, 255, 255), (232, 232, 232)
GOAL = (214, 240, 214)
RED, BLUE, PATH = (220, 40, 40), (40, 80, 220), (240, 150, 150)


def draw_workspace(state: np.ndarray, relation: str | None, path: np.ndarray | None, margin: float = rel.MARGIN_PX,
                   size: float = rel.WORKSPACE_SIZE, annotations: bool = True) -> np.ndarray:
    """Image (RENDER_PX, RENDER_PX, 3) uint8: goal region shaded, red path, blue and red markers.

    ``annotations=False`` draws the scene alone, as a camera would see it: the floor grid and the two markers,
    without the task's overlays (goal region, path), so ``relation`` and ``path`` are not read. The camera
    observation of ``nesyctl.wrappers.PixelObservation`` is this image.
    """
    scale = RENDER_PX / size
    image = np.empty((RENDER_PX, RENDER_PX, 3), dtype=np.uint8)
    image[:] = WHITE
    if annotations:
        centers = (np.arange(RENDER_PX) + 0.5) / scale  # pixel centres in workspace coordinates
        axis, sign = rel.axis_and_sign(relation)
        line = rel.goal_line(state, relation, margin)
        inside = sign * (centers - line) >= 0
        if axis == 0:
            image[:, inside] = GOAL
        else:
            image[inside, :] = GOAL
    image[:: RENDER_PX // 8, :] = np.minimum(image[:: RENDER_PX // 8, :], GRID)  # a 100 px grid
    image[:, :: RENDER_PX // 8] = np.minimum(image[:, :: RENDER_PX // 8], GRID)
    if annotations:
        for start, end in zip(path[:-1], path[1:], strict=True):
            for t in np.linspace(0.0, 1.0, 24):
                _disc(image, start + t * (end - start), 3.0, PATH, scale)
    _disc(image, state[2:4], MARKER_RADIUS_PX, BLUE, scale)
    _disc(image, state[0:2], MARKER_RADIUS_PX, RED, scale)
    return image


def _disc(image: np.ndarray, center: np.ndarray, radius: float, color: tuple[int, int, int], scale: float) -> None:
    cx, cy, r = center[0] * scale, center[1] * scale, radius * scale
    x0, x1 = int(max(0, cx - r - 1)), int(min(image.shape[1], cx + r + 2))
    y0, y1 = int(max(0, cy - r - 1)), int(min(image.shape[0], cy + r + 2))
    if x0 >= x1 or y0 >= y1:
        return
    ys, xs = np.mgrid[y0:y1, x0:x1]
    mask = (xs + 0.5 - cx) ** 2 + (ys + 0.5 - cy) ** 2 <= r * r
    image[y0:y1, x0:x1][mask] = color
