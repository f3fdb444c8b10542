"""Perception for control from pixels: the markers' positions from the camera image, by colour segmentation.

The camera image (``nesyctl.wrappers.PixelObservation``) shows a red and a blue disc of known radius on a
white floor with a light grey grid. For each colour, a pixel's *colour score* is how much its own channel
exceeds the larger of the other two (red: R - max(G, B), 180 for the red marker, about 0 for the floor);
the score map is smoothed (Gaussian, scikit-image) against pixel noise and thresholded at half the marker's
score, and the largest connected region is the marker (``skimage.measure``).

Its centre is the region's centroid, which is exact up to pixelization for a whole disc. A disc cut by the
image edge (a marker within its radius of the border) or partly hidden (red is drawn over blue) has a
biased centroid, so then a circle of the known radius is fitted (scipy least squares) to the region's
contour, leaving out the contour pieces that run along the image edge or along the occluding marker.

A marker that shows fewer than ``min_pixels`` pixels counts as hidden (blue exactly under red, or washed out
by noise). ``detect`` then returns nan for it; ``locate`` falls back to where it was last seen in this
episode (blue never moves, so for blue that is exact) or, if it was never seen, raises
:class:`MarkerNotVisibleError` with a message that says so.

Measured (``benchmarks/bench_perception.py``): see docs/robustness.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nesyctl.errors import NesyctlError
from nesyctl.relations import WORKSPACE_SIZE
from nesyctl.rendering import BLUE, MARKER_RADIUS_PX, RED

MARKERS = ("red", "blue")
_OWN_CHANNEL = {"red": 0, "blue": 2}
EDGE_PX = 1.0  # contour points this close to the image border lie on the cut, not on the disc
OCCLUSION_PX = 2.0  # blue contour points this close to red pixels lie on the occlusion, not on the disc
MIN_FIT_POINTS = 6


class MarkerNotVisibleError(NesyctlError):
    """A marker cannot be found in the camera image and there is no earlier sighting to fall back to."""


def colour_score(colour: tuple[int, int, int], channel: int) -> int:
    """How far a colour's own channel exceeds the larger other channel (red marker: 220 - 40 = 180)."""
    return int(colour[channel]) - max(int(c) for i, c in enumerate(colour) if i != channel)


@dataclass(frozen=True)
class PerceptionConfig:
    """Segmentation settings; the defaults are measured (benchmarks/bench_perception.py)."""

    smoothing: float = 1.0  # Gaussian sigma (image px) applied to the colour score before thresholding
    threshold_fraction: float = 0.5  # of the marker's own colour score
    min_pixels: int = 12  # a smaller region is noise, or a marker that is (nearly) hidden
    fallback: str = "last_seen"  # for a hidden marker: "last_seen" in this episode, or "error"
    workspace_size: float = WORKSPACE_SIZE

    def __post_init__(self) -> None:
        from nesyctl.errors import ConfigError

        if self.smoothing < 0:
            raise ConfigError(f"smoothing must be >= 0 image px, got {self.smoothing}")
        if not 0.0 < self.threshold_fraction < 1.0:
            raise ConfigError(f"threshold_fraction must be in (0, 1), got {self.threshold_fraction}")
        if self.min_pixels < 1:
            raise ConfigError(f"min_pixels must be >= 1, got {self.min_pixels}")
        if self.fallback not in ("last_seen", "error"):
            raise ConfigError(f"fallback must be 'last_seen' or 'error', got {self.fallback!r}")


@dataclass(frozen=True)
class Detection:
    """What one image shows: the state (nan for a hidden marker) and how many pixels each marker covered."""

    state: np.ndarray  # (x_r, y_r, x_b, y_b) in workspace px
    pixels: tuple[int, int]  # (red, blue) region sizes in image px
    fitted: tuple[bool, bool]  # whether the centre came from a circle fit (cut or occluded disc)

    @property
    def visible(self) -> tuple[bool, bool]:
        return (not np.isnan(self.state[0]), not np.isnan(self.state[2]))


class MarkerPerception:
    """image (H, W, 3) uint8 -> (x_r, y_r, x_b, y_b); ``reset()`` at each episode start (for the fallback)."""

    def __init__(self, config: PerceptionConfig | None = None) -> None:
        self.config = config or PerceptionConfig()
        self._last: np.ndarray | None = None

    def reset(self) -> None:
        self._last = None

    def locate(self, image: np.ndarray) -> np.ndarray:
        """The state seen in ``image``; a hidden marker falls back to its last sighting (or raises)."""
        detection = self.detect(image)
        state = detection.state.copy()
        for index, (name, visible) in enumerate(zip(MARKERS, detection.visible, strict=True)):
            if visible:
                continue
            if self.config.fallback == "error" or self._last is None:
                raise MarkerNotVisibleError(
                    f"the {name} marker is not visible in the camera image ({detection.pixels[index]} px of its "
                    f"colour, {self.config.min_pixels} needed) and was not seen earlier in this episode; it is "
                    "hidden under the other marker or washed out by noise (lower --pixel-noise or --blur)")
            state[2 * index: 2 * index + 2] = self._last[2 * index: 2 * index + 2]
        self._last = state.copy()
        return state

    def detect(self, image: np.ndarray) -> Detection:
        from scipy import ndimage

        image = np.asarray(image)
        if image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"expected an (H, W, 3) RGB image, got shape {image.shape}")
        scale = image.shape[1] / self.config.workspace_size
        masks = {name: self._segment(image, name) for name in MARKERS}
        red_zone = ndimage.binary_dilation(masks["red"], iterations=int(np.ceil(OCCLUSION_PX)))
        state, pixels, fitted = np.full(4, np.nan), [0, 0], [False, False]
        for index, name in enumerate(MARKERS):
            mask = masks[name]
            pixels[index] = int(mask.sum())
            if pixels[index] < self.config.min_pixels:
                continue
            occluder = red_zone if name == "blue" else None
            centre, fitted[index] = _centre(mask, occluder, MARKER_RADIUS_PX * scale)
            state[2 * index: 2 * index + 2] = np.clip((centre[::-1] + 0.5) / scale, 0.0,
                                                      self.config.workspace_size)  # (row, col) -> (x, y)
        return Detection(state, (pixels[0], pixels[1]), (fitted[0], fitted[1]))

    def _segment(self, image: np.ndarray, name: str) -> np.ndarray:
        """The largest connected region whose smoothed colour score passes the threshold (bool mask)."""
        from skimage.filters import gaussian
        from skimage.measure import label

        channel = _OWN_CHANNEL[name]
        first, second = (c for c in range(3) if c != channel)
        pixels = image.astype(np.int16)
        score = (pixels[..., channel] - np.maximum(pixels[..., first], pixels[..., second])).astype(np.float32)
        np.maximum(score, 0.0, out=score)  # the other marker counts as floor, so smoothing stays symmetric
        if self.config.smoothing > 0:
            score = gaussian(score, sigma=self.config.smoothing, preserve_range=True)
        marker_score = colour_score(RED if name == "red" else BLUE, channel)
        regions = label(score >= self.config.threshold_fraction * marker_score, connectivity=2)
        if regions.max() == 0:
            return np.zeros(score.shape, dtype=bool)
        sizes = np.bincount(regions.ravel())
        sizes[0] = 0
        return regions == int(np.argmax(sizes))


def _centre(mask: np.ndarray, occluder: np.ndarray | None, radius: float) -> tuple[np.ndarray, bool]:
    """(row, col) centre of a disc region: the centroid if the disc is whole, else a fixed-radius circle fit."""
    rows, cols = np.nonzero(mask)
    centroid = np.array([rows.mean(), cols.mean()])
    height, width = mask.shape
    cut = rows.min() == 0 or cols.min() == 0 or rows.max() == height - 1 or cols.max() == width - 1
    hidden = occluder is not None and bool(np.any(occluder & _ring(mask)))
    if not (cut or hidden):
        return centroid, False
    from scipy.optimize import least_squares
    from skimage.measure import find_contours

    padded = np.pad(mask.astype(np.float64), 1)  # closes contours that run off the image
    points = np.concatenate(find_contours(padded, 0.5)) - 1.0
    keep = ((points[:, 0] > EDGE_PX - 0.5) & (points[:, 1] > EDGE_PX - 0.5)
            & (points[:, 0] < height - 0.5 - EDGE_PX) & (points[:, 1] < width - 0.5 - EDGE_PX))
    if occluder is not None:
        near = occluder[np.clip(np.rint(points[:, 0]).astype(int), 0, height - 1),
                        np.clip(np.rint(points[:, 1]).astype(int), 0, width - 1)]
        keep &= ~near
    arc = points[keep]
    if len(arc) < MIN_FIT_POINTS:
        return centroid, False
    fit = least_squares(lambda c: np.hypot(arc[:, 0] - c[0], arc[:, 1] - c[1]) - radius, centroid)
    return fit.x, True


def _ring(mask: np.ndarray) -> np.ndarray:
    """The pixels just outside a region (where an occluding marker would touch it)."""
    from scipy import ndimage

    return ndimage.binary_dilation(mask, iterations=1) & ~mask
