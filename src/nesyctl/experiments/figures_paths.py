"""Figures over time and space: distance-to-goal curves (paper Figs. 5 and S3) and example trajectories.

Curves: the normalized distance d_bar_t (paper Eq. 30) of every episode, padded with its final value up to the
horizon, then mean ± std per method, pooled over models. Trajectories: the red marker's path in the 800 x 800
workspace (y grows downward, as in the environment), the blue reference marker and the shaded goal region.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from nesyctl import metrics  # noqa: E402
from nesyctl.experiments import aggregate  # noqa: E402
from nesyctl.experiments.figures import TALL, WIDE, colour, label, save  # noqa: E402
from nesyctl.relations import MARGIN_PX, WORKSPACE_SIZE, goal_line  # noqa: E402

SPREAD_ALPHA = 0.2
GOAL_ALPHA = 0.15
TRAJECTORIES_PER_METHOD = 3
TRAJECTORY_RELATION = "right_of"  # the task of the paper's Table 1 and Fig. 5
PANEL_SIZE = 3.6
CURVE_FLOOR = -0.02  # a little below 0 so that a curve at the goal stays visible


def _draw_curves(axis: plt.Axes, results: aggregate.Results, relation: str, horizon: int | None) -> None:
    for method in results.methods:
        records = results.method_records(method, relation)
        if not records:
            continue
        mean, std = metrics.curve_mean_std(records, horizon)
        steps = np.arange(mean.size)
        axis.plot(steps, mean, color=colour(method), label=f"{label(method)} (n={len(records)})")
        axis.fill_between(steps, np.clip(mean - std, 0, None), mean + std, color=colour(method),
                          alpha=SPREAD_ALPHA)
    axis.set(xlabel="step t", ylabel="normalized distance to goal", title=relation)
    axis.set_ylim(bottom=CURVE_FLOOR)
    axis.legend(fontsize="small")


def convergence(results: aggregate.Results, folder: Path, relation: str, horizon: int | None) -> Path:
    """Fig. 5 for one relation: d_bar_t mean ± std per method."""
    figure, axis = plt.subplots(figsize=(WIDE * 0.75, TALL))
    _draw_curves(axis, results, relation, horizon)
    return save(figure, folder / f"convergence_norm_{relation}.png")


def convergence_all(results: aggregate.Results, folder: Path, horizon: int | None) -> Path:
    """Fig. S3: the four relations as 2 x 2 panels."""
    count = len(results.relations)
    columns = 2 if count > 1 else 1
    rows = (count + columns - 1) // columns
    figure, axes = plt.subplots(rows, columns, figsize=(WIDE * 0.65 * columns, TALL * rows), squeeze=False)
    for axis, relation in zip(axes.flat, results.relations, strict=False):
        _draw_curves(axis, results, relation, horizon)
    for axis in list(axes.flat)[count:]:
        axis.set_visible(False)
    return save(figure, folder / "convergence_norm_all.png")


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
