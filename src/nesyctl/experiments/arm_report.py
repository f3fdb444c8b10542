"""The report of an arm sweep: per-family tables, success and failure-cause figures, the table seen from above.

``write_arm_report(directory)`` reads the folder's rows (``nesyctl reproduce --suite arm``) and writes
``report/``: ``arm_families`` (method x model x family: success rate with its Wilson 95 % interval, partial
credit, env steps, wall time, the share that knocked an object off the table, failure causes, decision time,
camera reading error), ``arm_overall`` (per method and model), ``arm_success_by_family.png``,
``arm_failures.png`` (why episodes failed, per method and family) and one ``arm_paths_<family>.png`` drawing
the first episode of each family as every method played it: the objects' and the hand's paths on the board.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nesyctl.arm.rollout import FAILURES, summarize_arm
from nesyctl.experiments.family_report import Cells, ReportKind, write_family_report
from nesyctl.experiments.figures import colour, grouped_bars, label, plt, save
from nesyctl.experiments.report import ReportFiles
from nesyctl.experiments.tables import fmt
from nesyctl.scenes.rendering import COLOR_RGB

PANEL_IN = 3.4
HAND_COLOUR = "#555555"


def _values(s: dict) -> list[str]:
    return [fmt(s["mean_env_steps"], 1), fmt(s["mean_wall_s"], 2), fmt(s["knocked_off_rate"], 3),
            *(str(s["failures"][cause]) for cause in FAILURES), fmt(s["mean_decision_ms"], 0),
            fmt(s["mean_reading_error_mm"], 2)]


def _series(cells: dict, families: list[str]) -> tuple[dict, dict, dict]:
    series, colours, labels = {}, {}, {}
    for method, model, _family in cells:
        name = f"{method}|{model}"
        if name in series:
            continue
        series[name] = [summarize_arm(cells[method, model, f])["success_rate"] if cells.get((method, model, f))
                        else float("nan") for f in families]
        colours[name] = colour(method)
        labels[name] = label(method) + ("" if model == "-" else f" ({model})")
    return series, colours, labels


def success_by_family(cells: dict, families: list[str], folder: Path) -> Path:
    series, colours, labels = _series(cells, families)
    figure, axis = plt.subplots(figsize=(8.5, 4.0))
    grouped_bars(axis, families, series, colours=colours, labels=labels)
    axis.set_ylim(0, 1.2)
    axis.set_ylabel("success rate")
    axis.set_title("Arm success rate by task family")
    return save(figure, folder / "arm_success_by_family.png")


def failure_causes(cells: dict, folder: Path) -> Path:
    keys = sorted(cells)
    counts = np.array([[sum(1 for r in cells[key] if not r["success"] and r["failure"] == cause) for cause in FAILURES]
                       for key in keys], dtype=float)
    totals = np.array([len(cells[key]) for key in keys], dtype=float)
    figure, axis = plt.subplots(figsize=(max(6.0, 0.5 * len(keys) + 2), 4.0))
    bottom = np.zeros(len(keys))
    for index, cause in enumerate(FAILURES):
        share = counts[:, index] / np.maximum(totals, 1)
        axis.bar(np.arange(len(keys)), share, bottom=bottom, label=cause, color=plt.cm.tab10(index))
        bottom += share
    axis.set_xticks(np.arange(len(keys)), [f"{label(m)}\n{f}" for m, _, f in keys], fontsize=7, rotation=60)
    axis.set_ylabel("share of episodes")
    axis.set_ylim(0, max(0.05, float(bottom.max()) * 1.3))
    axis.set_title("Why arm episodes failed")
    axis.legend(fontsize="small", ncol=len(FAILURES))
    return save(figure, folder / "arm_failures.png")


def arm_paths(rows: list[dict], family: str, folder: Path) -> Path | None:
    first: dict[tuple[str, str], dict] = {}
    for row in sorted(rows, key=lambda r: r["episode"]):
        if row["family"] == family:
            first.setdefault((row["method"], row["model"]), row)
    if not first:
        return None
    episode = min(r["episode"] for r in first.values())
    panels = [(key, row) for key, row in first.items() if row["episode"] == episode]
    figure, axes = plt.subplots(1, len(panels), figsize=(PANEL_IN * len(panels), PANEL_IN + 0.6), squeeze=False)
    for axis, ((method, model), row) in zip(axes[0], panels, strict=True):
        positions = np.asarray(row["positions"], dtype=float)  # (T + 1, n, 2) board px
        hand = np.asarray(row["gripper"], dtype=float)[:, :2] * 2000.0  # table metres -> board px
        axis.plot(hand[:, 0], hand[:, 1], ":", color=HAND_COLOUR, linewidth=0.8, alpha=0.7)
        for index, item in enumerate(row["objects"]):
            rgb = np.array(COLOR_RGB[item["color"]]) / 255.0
            moved = not np.allclose(positions[:, index], positions[0, index], atol=2.0)
            axis.plot(positions[:, index, 0], positions[:, index, 1], "-", color=rgb, alpha=0.8 if moved else 0.2)
            axis.scatter(*positions[0, index], color=rgb, marker="o", s=30, alpha=0.5)
            axis.scatter(*positions[-1, index], color=rgb, marker="*" if moved else "o", s=110 if moved else 30)
            axis.annotate(item["id"].replace("_", " "), positions[-1, index], fontsize=6, alpha=0.8)
        axis.set_xlim(0, 800)
        axis.set_ylim(800, 0)  # the board's image coordinates: "above" is the table's far side
        axis.set_aspect("equal")
        outcome = "success" if row["success"] else f"{row['failure']}, partial {row['partial_credit']:.2f}"
        axis.set_title(f"{label(method)}{'' if model == '-' else ' ' + model}\n{outcome}, {row['steps']} steps",
                       fontsize=8)
        axis.tick_params(labelsize=6)
    figure.suptitle(f"{family}, episode {episode}: {panels[0][1]['instruction'][:110]}", fontsize=8)
    return save(figure, folder / f"arm_paths_{family}.png")


def _figures(rows: list[dict], cells: Cells, families: list[str], folder: Path) -> list[Path]:
    return [success_by_family(cells, families, folder), failure_causes(cells, folder)] if rows else []


ARM_REPORT = ReportKind(
    suite="arm", name="arm", title="Arm",
    caption="Per method, model and task family: success (every step completed on settled positions, out of the "
            "hand and at rest; nothing else displaced more than 2 cm; nothing fell), partial credit (share of "
            "steps completed), mean env steps (25 per simulated second) and wall time per episode, the share "
            "of episodes that knocked an object off the table, the causes of failure, the mean time of one "
            "model decision and, with --obs pixels, the camera's mean position error.",
    summarize=summarize_arm, columns=("env steps", "wall s", "knocked off", *FAILURES, "decision ms",
                                      "reading error mm"),
    values=_values, figures=_figures, paths=arm_paths)


def write_arm_report(directory: Path) -> ReportFiles:
    """Tables and figures of an arm sweep into ``directory/report/``; returns what was written."""
    return write_family_report(directory, ARM_REPORT)
