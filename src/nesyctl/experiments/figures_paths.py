"""Figures over time and space: distance-to-goal curves (paper Figs. 5 and S3) and example trajectories.

Curves: the normalized distance d_bar_t (paper Eq. 30) of every episode, padded with its final value up to the
horizon, then the median and interquartile band per method, pooled over models (mean ± std ran far past the
data on the skewed LLM-only runs). Where one method's band reaches past 1.5 the y axis stops there, and the
figure's caption and the panel say which method runs past the top, and how far.
Trajectories: the red marker's path in the 800 x 800 workspace (y grows downward, as in the environment), the
blue reference marker and the shaded goal region.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from nesyctl import metrics  # noqa: E402
from nesyctl.experiments import aggregate  # noqa: E402
from nesyctl.experiments.figures import CAPTION_MARGIN, TALL, WIDE, colour, label, save  # noqa: E402
from nesyctl.relations import MARGIN_PX, WORKSPACE_SIZE, goal_line  # noqa: E402

SPREAD_ALPHA = 0.2
GOAL_ALPHA = 0.15
TRAJECTORIES_PER_METHOD = 3
TRAJECTORY_RELATION = "right_of"  # the task of the paper's Table 1 and Fig. 5
PANEL_SIZE = 3.6
CURVE_FLOOR = -0.02  # a little below 0 so that a curve at the goal stays visible
CURVE_QUANTILES = (25.0, 50.0, 75.0)  # the band is the interquartile range, the line the median
# d_bar_t = 1 is the start distance; a band that reaches past 1.5 (half as far again from the goal as at the
# start) would squash the other methods' curves to the axis, so the axis stops there and the caption says so
CURVE_CLIP = 1.5
CURVE_HEADROOM = 1.05
CAPTION_FONT = "small"
LINESTYLES = {"dl": "--"}  # DL-only is the oracle that LLM+DL often matches exactly: dashed, so both show


@dataclass(frozen=True)
class CurveBand:
    """One method's padded d_bar_t curves on one relation: quartiles per step t = 0 .. T."""

    method: str
    episodes: int
    lower: np.ndarray
    median: np.ndarray
    upper: np.ndarray


def curve_bands(results: aggregate.Results, relation: str, horizon: int | None) -> list[CurveBand]:
    """Median and interquartile band of every method's curves (episodes that ended keep their last value)."""
    bands = []
    for method in results.methods:
        records = results.method_records(method, relation)
        curves = metrics.padded_curves(records, horizon)
        if curves.shape[0] == 0:
            continue
        lower, median, upper = np.percentile(curves, CURVE_QUANTILES, axis=0)
        bands.append(CurveBand(method, curves.shape[0], lower, median, upper))
    return bands


def _draw_curves(axis: plt.Axes, bands: list[CurveBand], relation: str, clip: bool) -> list[str]:
    """Draw the bands; with ``clip`` the y axis stops at CURVE_CLIP. Returns the methods that go past it."""
    beyond = []
    for band in bands:
        steps = np.arange(band.median.size)
        axis.fill_between(steps, band.lower, band.upper, color=colour(band.method), alpha=SPREAD_ALPHA)
        axis.plot(steps, band.median, color=colour(band.method), linestyle=LINESTYLES.get(band.method, "-"),
                  label=f"{label(band.method)} (n={band.episodes})", zorder=4 if band.method in LINESTYLES else 3)
        if clip and band.upper.max() > CURVE_CLIP:
            median = f"median up to {band.median.max():.1f}, " if band.median.max() > CURVE_CLIP else ""
            beyond.append(f"{label(band.method)}: {median}upper quartile up to {band.upper.max():.1f}")
    top = CURVE_CLIP if clip else max([CURVE_HEADROOM, *(CURVE_HEADROOM * b.upper.max() for b in bands)])
    axis.set(xlabel="step t", ylabel="normalized distance to goal", title=relation, ylim=(CURVE_FLOOR, top))
    if bands:
        axis.set_xlim(0, max(b.median.size for b in bands) - 1)
    axis.xaxis.set_major_locator(MaxNLocator(integer=True))
    if beyond:
        axis.text(0.98, 0.97, "clipped at the top:\n" + "\n".join(beyond), transform=axis.transAxes, ha="right",
                  va="top", fontsize="x-small", color="dimgray")
    axis.legend(fontsize="small", loc="center right")
    return beyond


def _caption(figure: plt.Figure, clipped: bool) -> None:
    text = ("Median (line) and interquartile band (25-75 %) of the normalized distance d_bar_t over episodes, "
            "pooled over models; an episode that ended keeps its last value.")
    if clipped:
        text += (f"\nThe y axis stops at {CURVE_CLIP:g} (1 = the start distance) so that the other curves stay "
                 "readable; a panel names each method whose band runs past the top, and how far.")
    figure.text(0.5, 0.0, text, ha="center", va="bottom", fontsize=CAPTION_FONT, wrap=True)


def _needs_clip(bands: list[CurveBand]) -> bool:
    return any(band.upper.max() > CURVE_CLIP for band in bands)


def convergence(results: aggregate.Results, folder: Path, relation: str, horizon: int | None) -> Path:
    """Fig. 5 for one relation: d_bar_t median and interquartile band per method."""
    bands = curve_bands(results, relation, horizon)
    figure, axis = plt.subplots(figsize=(WIDE * 0.75, TALL + 0.5))
    clipped = bool(_draw_curves(axis, bands, relation, _needs_clip(bands)))
    _caption(figure, clipped)
    return save(figure, folder / f"convergence_norm_{relation}.png", bottom=CAPTION_MARGIN * (1 + clipped))


def convergence_all(results: aggregate.Results, folder: Path, horizon: int | None) -> Path:
    """Fig. S3: the four relations as 2 x 2 panels, one y range for all (clipped where one method dwarfs)."""
    count = len(results.relations)
    columns = 2 if count > 1 else 1
    rows = (count + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(WIDE * 0.65 * columns, TALL * rows + 0.5),
                                squeeze=False)
    per_relation = [curve_bands(results, relation, horizon) for relation in results.relations]
    clip = any(_needs_clip(bands) for bands in per_relation)
    clipped = False
    for axis, relation, bands in zip(axes.flat, results.relations, per_relation, strict=False):
        clipped = bool(_draw_curves(axis, bands, relation, clip)) or clipped
    for axis in list(axes.flat)[count:]:
        axis.set_visible(False)
    _caption(figure, clipped)
    return save(figure, folder / "convergence_norm_all.png", bottom=CAPTION_MARGIN * (1 + clipped) / rows)


def _goal_region(axis: plt.Axes, start_state: list[float], relation: str) -> None:
    """Shade where G(s, T) holds for the episode's blue marker."""
    line = goal_line(start_state, relation, MARGIN_PX)
    size = WORKSPACE_SIZE
    if relation == "right_of":
        axis.axvspan(line, size, color="green", alpha=GOAL_ALPHA)
    elif relation == "left_of":
        axis.axvspan(0, line, color="green", alpha=GOAL_ALPHA)
    elif relation == "above":
        axis.axhspan(0, line, color="green", alpha=GOAL_ALPHA)
    else:
        axis.axhspan(line, size, color="green", alpha=GOAL_ALPHA)


def trajectories(results: aggregate.Results, folder: Path,
                 count: int = TRAJECTORIES_PER_METHOD) -> Path:
    """The first few episodes of one relation: a row per method, a column per episode (same start per column,
    as every method gets the same seeds), each with its own goal region."""
    relation = TRAJECTORY_RELATION if TRAJECTORY_RELATION in results.relations else results.relations[0]
    panels = [(method, results.models_of(method)[0]) for method in results.methods
              if results.models_of(method)]
    columns = max(1, min(count, max(len(results.cell(m, model, relation)) for m, model in panels)))
    size = (PANEL_SIZE * columns, PANEL_SIZE * len(panels))
    figure, axes = plt.subplots(len(panels), columns, figsize=size, squeeze=False)
    for row, (method, model) in zip(axes, panels, strict=True):
        episodes = results.cell(method, model, relation)[:columns]
        for axis in row[len(episodes):]:
            axis.set_visible(False)
        for axis, record in zip(row, episodes, strict=False):
            path = np.asarray(record["trajectory"], dtype=float)
            blue = record["start_state"][2:]
            _goal_region(axis, record["start_state"], relation)
            axis.plot(path[:, 0], path[:, 1], "-o", color="red", markersize=2.5, linewidth=1.2)
            axis.plot(path[0, 0], path[0, 1], "s", color="darkred", markersize=5)
            axis.plot(blue[0], blue[1], "o", color="blue", markersize=8)
            steps = record["steps"]
            outcome = f"success in {steps}" if record["success"] else f"failed after {steps}"
            axis.set(xlim=(0, WORKSPACE_SIZE), ylim=(WORKSPACE_SIZE, 0), aspect="equal")
            axis.set_title(f"{label(method)} ({model}) #{record.get('episode', '?')}: {outcome}",
                           fontsize="small")
            axis.tick_params(labelsize="x-small")
    figure.suptitle(f"Example trajectories, {relation}: red path from the square, blue reference, "
                    "shaded goal region", fontsize="small")
    return save(figure, folder / "trajectories.png")
