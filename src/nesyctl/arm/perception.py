"""Where the objects are, from the top camera: colour segmentation, shape matching and MuJoCo's depth image.

``TablePerception(objects).locate(rgb, depth, previous)`` returns each object's table position (n, 3) in
metres, NaN where it is not seen. Pixels of each colour (hue and saturation, scikit-image) whose surface lies
5 mm to 8 cm above the table (the depth image; the arm's blue links are higher, the table and floor lower)
form connected components. Among the objects of one colour the components are matched to shapes by their
solidity, extent, eccentricity and area against each shape's footprint (:func:`nesyctl.arm.shapes.footprint`),
one object per component (Hungarian assignment, scipy), and, given the previous estimates, by how far each
component lies from them (objects do not jump). A match costlier than ``UNMATCHED_COST``, or a component
smaller than ``MIN_VISIBLE`` of its shape's footprint (too occluded to place it), leaves the object unseen.
The centre is the component's centroid, moved by the shape's offset between footprint centroid and reference
point (only the moon has one), cast from the camera at the height the depth image gives the top face; the
object's centre lies half its height lower.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment
from skimage.color import rgb2hsv
from skimage.measure import label, regionprops

from nesyctl.arm import constants as c
from nesyctl.arm.mjcf import CAMERA_FOVY_DEG, CAMERA_HEIGHT_M
from nesyctl.arm.shapes import footprint, footprint_area, footprint_centroid

HUES = {"red": ((0.95, 1.0), (0.0, 0.04)), "yellow": ((0.09, 0.2),), "green": ((0.25, 0.45),),
        "blue": ((0.56, 0.7),)}
MIN_SATURATION, MIN_VALUE = 0.45, 0.2
SURFACE_M = (0.005, 0.08)  # object tops lie between 2.5 cm (one) and 5 cm (a stack) above the table
MIN_VISIBLE = 0.5  # share of a shape's footprint a component must show to be measured
SHAPE_WEIGHTS = np.array([1.0, 1.0, 1.0])  # cost of a solidity, extent and eccentricity mismatch
AREA_WEIGHT = 0.5  # cost per unit of |log(seen area / footprint area)|
TRACK_SCALE_M = 0.01  # with a previous estimate: one unit of cost per cm away from it
UNMATCHED_COST = 2.0  # a match dearer than this leaves the object unseen


def _polygon_stats(shape: str, px_per_m: float = 4000.0) -> tuple[float, np.ndarray, np.ndarray]:
    """Area (m^2), centroid (m, board axes) and (solidity, extent, eccentricity) of a shape's footprint, measured
    on its rasterization as the camera's components are."""
    from skimage.draw import polygon

    outline = footprint(shape)
    pixels = (outline - outline.min(axis=0)) * px_per_m + 2
    mask = np.zeros((int(pixels[:, 1].max()) + 4, int(pixels[:, 0].max()) + 4), dtype=np.uint8)
    mask[polygon(pixels[:, 1], pixels[:, 0], mask.shape)] = 1
    region = regionprops(mask)[0]
    features = np.array([region.solidity, region.extent, region.eccentricity])
    return footprint_area(shape), footprint_centroid(shape), features


SHAPE_STATS = {shape: _polygon_stats(shape) for shape in ("cube", "star", "moon", "pentagon")}


class TablePerception:
    """Locates the objects of one scene (``objects``: {"color", "shape"} in the env's order) in camera frames."""

    def __init__(self, objects: list[dict], size: int) -> None:
        self.objects = [(item["color"], item["shape"]) for item in objects]
        self.size = size
        self.focal = (size / 2) / math.tan(math.radians(CAMERA_FOVY_DEG) / 2)  # px

    def metres_per_px(self, height: float) -> float:
        return (CAMERA_HEIGHT_M - height) / self.focal

    def locate(self, rgb: np.ndarray, depth: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """(n, 3) table positions (NaN rows for objects not seen) from one RGB frame and its depth (m);
        ``previous`` estimates, if given, make a component far from an object's last estimate a worse match."""
        hsv = rgb2hsv(rgb)
        surface = CAMERA_HEIGHT_M - depth  # height above the table of what each pixel sees
        low = (surface > SURFACE_M[0]) & (surface < SURFACE_M[1])
        coloured = (hsv[..., 1] > MIN_SATURATION) & (hsv[..., 2] > MIN_VALUE) & low
        found = np.full((len(self.objects), 3), np.nan)
        for color in dict.fromkeys(color for color, _ in self.objects):
            mask = coloured & np.any([(hsv[..., 0] >= a) & (hsv[..., 0] <= b) for a, b in HUES[color]], axis=0)
            regions = [r for r in regionprops(label(mask, connectivity=2)) if r.area >= 4]
            members = [k for k, (item_color, _) in enumerate(self.objects) if item_color == color]
            if regions:
                self._assign(regions, members, surface, found, previous)
        return found

    def _place(self, region, shape: str, surface: np.ndarray) -> tuple[np.ndarray, float]:
        """The table position a component implies for an object of ``shape``, and the share of its footprint
        the component shows."""
        area, centroid, _ = SHAPE_STATS[shape]
        top = float(np.median(surface[tuple(region.coords.T)]))
        scale = self.metres_per_px(top)
        row_px, col_px = region.centroid
        x = c.WORKSPACE_M / 2 + (col_px + 0.5 - self.size / 2) * scale - centroid[0]
        y = c.WORKSPACE_M / 2 + (row_px + 0.5 - self.size / 2) * scale - centroid[1]
        return np.array([x, y, top - c.OBJECT_HEIGHT_M / 2]), region.area * scale**2 / area

    def _assign(self, regions, members: list[int], surface: np.ndarray, found: np.ndarray,
                previous: np.ndarray | None) -> None:
        cost = np.full((len(members), len(regions) + len(members)), UNMATCHED_COST)  # + one "not seen" each
        places = {}
        for row, k in enumerate(members):
            shape = self.objects[k][1]
            expected = SHAPE_STATS[shape][2]
            for column, region in enumerate(regions):
                place, seen = self._place(region, shape, surface)
                places[row, column] = (place, seen)
                features = np.array([region.solidity, region.extent, region.eccentricity])
                cost[row, column] = (float(SHAPE_WEIGHTS @ np.abs(features - expected))
                                     + AREA_WEIGHT * abs(math.log(max(seen, 1e-3))))
                if previous is not None and np.isfinite(previous[k, 0]):
                    cost[row, column] += float(np.linalg.norm(place[:2] - previous[k, :2])) / TRACK_SCALE_M
        for row, column in zip(*linear_sum_assignment(cost), strict=True):
            if column < len(regions) and places[row, column][1] >= MIN_VISIBLE:
                found[members[row]] = places[row, column][0]
