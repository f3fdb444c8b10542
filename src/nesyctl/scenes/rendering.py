"""Headless drawing of a scene with Pillow: shapes in their colours, the active step's goal region, paths."""

from __future__ import annotations

import math

import numpy as np
from PIL import Image, ImageDraw

from nesyctl.scenes import constants as c
from nesyctl.scenes.program import IN_REGION, SHIFTS, SIDES

RENDER_PX = 400  # the 800 px workspace at half scale, as the paper task's render
WHITE, GRID, GOAL, PATH_ALPHA = (255, 255, 255), (232, 232, 232), (214, 240, 214), 0.45
COLOR_RGB = {"red": (220, 40, 40), "blue": (40, 80, 220), "green": (40, 160, 60), "yellow": (225, 185, 20)}


def _polygon(cx: float, cy: float, radius: float, points: int, inner: float | None = None) -> list[tuple]:
    vertices = []
    count = points * (2 if inner else 1)
    for k in range(count):
        angle = -math.pi / 2 + k * 2 * math.pi / count
        r = radius if inner is None or k % 2 == 0 else radius * inner
        vertices.append((cx + r * math.cos(angle), cy + r * math.sin(angle)))
    return vertices


def _shape(draw: ImageDraw.ImageDraw, shape: str, cx: float, cy: float, r: float, fill: tuple) -> None:
    if shape == "cube":
        draw.rectangle((cx - r * 0.85, cy - r * 0.85, cx + r * 0.85, cy + r * 0.85), fill=fill)
    elif shape == "star":
        draw.polygon(_polygon(cx, cy, r, 5, inner=0.45), fill=fill)
    elif shape == "pentagon":
        draw.polygon(_polygon(cx, cy, r, 5), fill=fill)
    else:  # moon: a disc with a bite taken out
        draw.ellipse((cx - r, cy - r, cx + r, cy + r), fill=fill)
        draw.ellipse((cx - r * 0.35, cy - r * 1.05, cx + r * 1.45, cy + r * 0.75), fill=WHITE)


def _goal(draw: ImageDraw.ImageDraw, relation: str, anchor: np.ndarray, scale: float, side: int) -> None:
    ax, ay = anchor * scale
    if relation in SIDES or relation in SHIFTS:
        (dx, dy), margin = (SIDES[relation], c.SIDE_MARGIN_PX) if relation in SIDES else (
            SHIFTS[relation], c.SHIFT_DIAGONAL_PX if all(SHIFTS[relation]) else c.SHIFT_PX)
        m = margin * scale
        x0, x1 = (ax + m, side) if dx > 0 else ((0, ax - m) if dx < 0 else (0, side))
        y0, y1 = (ay + m, side) if dy > 0 else ((0, ay - m) if dy < 0 else (0, side))
        if x1 > x0 and y1 > y0:
            draw.rectangle((x0, y0, x1, y1), fill=GOAL)
        return
    if relation == "away_from":
        draw.rectangle((0, 0, side, side), fill=GOAL)
        r = c.AWAY_FROM_MIN_PX * scale
        draw.ellipse((ax - r, ay - r, ax + r, ay + r), fill=WHITE)
        return
    r = (c.REGION_RADIUS_PX if relation == IN_REGION else c.NEXT_TO_MAX_PX) * scale
    draw.ellipse((ax - r, ay - r, ax + r, ay + r), fill=GOAL)


def draw_scene(objects: list[dict], positions: np.ndarray, paths: list[list[np.ndarray]],
               goal: tuple[str, np.ndarray] | None = None, annotations: bool = True) -> np.ndarray:
    """(RENDER_PX, RENDER_PX, 3) uint8. ``objects`` are {"color", "shape"} dicts in ``positions`` order;
    ``goal`` is the active step's (relation, anchor); ``annotations=False`` draws only the objects."""
    scale = RENDER_PX / c.WORKSPACE_SIZE
    image = Image.new("RGB", (RENDER_PX, RENDER_PX), WHITE)
    draw = ImageDraw.Draw(image)
    if annotations and goal is not None:
        _goal(draw, goal[0], np.asarray(goal[1], dtype=float), scale, RENDER_PX)
    if annotations:
        for k in range(0, RENDER_PX, RENDER_PX // 8):
            draw.line((k, 0, k, RENDER_PX), fill=GRID)
            draw.line((0, k, RENDER_PX, k), fill=GRID)
        for index, path in enumerate(paths):
            if len(path) > 1:
                tint = tuple(int(255 - PATH_ALPHA * (255 - v)) for v in COLOR_RGB[objects[index]["color"]])
                draw.line([tuple(point * scale) for point in path], fill=tint, width=3)
    for item, (x, y) in zip(objects, positions, strict=True):
        _shape(draw, item["shape"], x * scale, y * scale, c.OBJECT_RADIUS_PX * scale, COLOR_RGB[item["color"]])
    return np.asarray(image, dtype=np.uint8).copy()
