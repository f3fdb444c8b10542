"""The report of a scene sweep: per-family tables, success and partial-credit figures, multi-object paths.

``write_scene_report(directory)`` reads the folder's rows (written by ``nesyctl reproduce --suite scenes``) and
writes ``report/`` (:mod:`nesyctl.experiments.family_report`): ``scene_families`` (method x model x family:
success rate with its Wilson 95 % interval, partial credit, steps against the optimal bound, decision time),
``scene_overall`` (the same per method and model), ``scene_success_by_family.png`` and one
``scene_paths_<family>.png`` drawing the first episode of each family as every method played it (drawn by
``figures_scenes``).
"""

from __future__ import annotations

from pathlib import Path

from nesyctl.experiments.family_report import Cells, ReportKind, write_family_report
from nesyctl.experiments.figures_scenes import scene_paths, success_by_family
from nesyctl.experiments.report import ReportFiles
from nesyctl.experiments.tables import fmt
from nesyctl.scenes.rollout import summarize_scenes


def _values(s: dict) -> list[str]:
    return [fmt(s["steps_over_optimal"], 3), fmt(s["mean_decision_ms"], 0), str(s["invalid_llm_outputs"])]


def _figures(rows: list[dict], cells: Cells, families: list[str], folder: Path) -> list[Path]:
    return [success_by_family(cells, families, folder)]


SCENE_REPORT = ReportKind(
    suite="scenes", name="scene", title="Scene",
    caption="Per method, model and task family: success (every step held when it completed, and the ones no "
            "later step disturbs still hold at the end), partial credit (share of steps completed), mean steps "
            "of successful episodes over their optimal bound, mean time of one model decision.",
    summarize=summarize_scenes, columns=("steps / optimal", "decision ms", "invalid outputs"),
    values=_values, figures=_figures, paths=scene_paths)


def write_scene_report(directory: Path) -> ReportFiles:
    """Tables and figures of a scene sweep into ``directory/report/``; returns what was written."""
    return write_family_report(directory, SCENE_REPORT)
