"""The report of a family sweep (:mod:`nesyctl.experiments.family_suite`): per-family and overall tables, figures.

``write_family_report(directory, kind)`` reads the folder's rows of ``kind.suite`` and writes ``report/``:
``<name>_families`` (method x model x family: episodes, success rate with its Wilson 95 % interval, partial
credit, then the world's own columns), ``<name>_overall`` (the same per method and model), the world's figures,
one path figure per family, and ``report.md`` embedding them with the cells that did not run. The scene and arm
reports (:mod:`nesyctl.experiments.scene_report`, :mod:`nesyctl.experiments.arm_report`) are its two kinds.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nesyctl.experiments.figures import label
from nesyctl.experiments.grid import options_text
from nesyctl.experiments.report import ReportFiles
from nesyctl.experiments.store import REPORT_DIR, ResultStore
from nesyctl.experiments.tables import Table, fmt

Cells = dict[tuple[str, str, str], list[dict]]


@dataclass(frozen=True)
class ReportKind:
    """What a world's report adds to the shared one: its names, summary, columns and figures."""

    suite: str  # the rows' "suite"
    name: str  # table names: arm_families, arm_overall
    title: str  # "Arm": "Arm results by family", "# Arm sweep: DIR"
    caption: str  # of the per-family table
    summarize: Callable[[list[dict]], dict[str, Any]]
    columns: Sequence[str]  # after "partial credit"
    values: Callable[[dict[str, Any]], list[str]]  # a summary's cells in those columns
    figures: Callable[[list[dict], Cells, list[str], Path], list[Path]]  # (rows, cells, families, folder)
    paths: Callable[[list[dict], str, Path], Path | None]  # one family's path figure, None without an episode


def family_cells(rows: list[dict]) -> Cells:
    """The rows by (method, model, family)."""
    cells: Cells = defaultdict(list)
    for row in rows:
        cells[row["method"], row["model"], row["family"]].append(row)
    return cells


def family_table(kind: ReportKind, name: str, title: str, caption: str, groups: dict[tuple, list[dict]],
                 keys: list[str]) -> Table:
    """One row per group: its key (the method as labelled), episodes, success, partial credit, the kind's values."""
    columns = [*keys, "episodes", "success rate [95 %]", "partial credit", *kind.columns]
    rows, raw = [], []
    for key, records in groups.items():
        s = kind.summarize(records)
        low, high = s["success_ci95"]
        rows.append([*[label(part) if i == 0 else part for i, part in enumerate(key)], str(s["episodes"]),
                     f"{fmt(s['success_rate'], 3)} [{fmt(low, 2)}, {fmt(high, 2)}]", fmt(s["partial_credit"], 3),
                     *kind.values(s)])
        raw.append(s)
    return Table(name, title, caption, columns, rows, raw)


def write_family_report(directory: Path, kind: ReportKind) -> ReportFiles:
    """Tables and figures of a family sweep into ``directory/report/``; returns what was written."""
    store = ResultStore(Path(directory))
    rows = [row for row in store.records() if row.get("suite") == kind.suite]
    folder = Path(directory) / REPORT_DIR
    folder.mkdir(parents=True, exist_ok=True)
    cells = family_cells(rows)
    families = list(dict.fromkeys(row["family"] for row in rows))
    overall: dict[tuple, list[dict]] = defaultdict(list)
    for (method, model, _family), records in cells.items():
        overall[method, model] += records
    tables = [
        family_table(kind, f"{kind.name}_families", f"{kind.title} results by family", kind.caption, cells,
                     ["method", "model", "family"]),
        family_table(kind, f"{kind.name}_overall", f"{kind.title} results overall", "All families pooled.", overall,
                     ["method", "model"]),
    ]
    table_files = {table.name: table.write(folder) for table in tables}
    figures = kind.figures(rows, cells, families, folder)
    figures += [path for family in families if (path := kind.paths(rows, family, folder)) is not None]
    index = folder / "report.md"
    options = store.manifest().get("config", {}).get("model_options", {}) if store.manifest_path.exists() else {}
    lines = [f"# {kind.title} sweep: {directory}", "", f"{len(rows)} episodes; model options: {options_text(options)}.",
             ""]
    for table in tables:
        lines += [f"## {table.title}", "", table.caption, "", table.to_markdown()]
    lines += ["## Figures", ""] + [f"![{path.stem}]({path.name})" for path in figures]
    errors = store.errors()
    if errors:
        lines += ["", "## Cells that did not run", ""] + [f"- {e['method']} {e['model']} {e['relation']}: "
                                                          f"{e['error']}" for e in errors[-20:]]
    index.write_text("\n".join(lines) + "\n", encoding="utf-8")
    files = ReportFiles(index)
    files.tables, files.figures = table_files, figures
    return files
