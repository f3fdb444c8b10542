"""The report of a scene sweep: per-family tables, success and partial-credit figures, multi-object paths.

``write_scene_report(directory)`` reads the folder's rows (written by ``nesyctl reproduce --suite scenes``) and
writes ``report/``: ``scene_families`` (method x model x family: success rate with its Wilson 95 % interval,
partial credit, steps against the optimal bound, decision time), ``scene_overall`` (the same per method and
model), ``scene_success_by_family.png`` and one ``scene_paths_<family>.png`` drawing the first episode of each
family as every method played it: each object's path from its start, the moved one highlighted.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import numpy as np

from nesyctl.experiments.figures import colour, grouped_bars, label, plt, save
from nesyctl.experiments.report import ReportFiles
from nesyctl.experiments.store import REPORT_DIR, ResultStore
from nesyctl.experiments.tables import Table, fmt
from nesyctl.scenes.rendering import COLOR_RGB
from nesyctl.scenes.rollout import summarize_scenes

PATH_PANEL = 3.4  # inches per method panel


def _cells(rows: list[dict]) -> dict[tuple[str, str, str], list[dict]]:
    cells: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for row in rows:
        cells[row["method"], row["model"], row["family"]].append(row)
    return cells


def _table(name: str, title: str, caption: str, groups: dict[tuple, list[dict]], key_columns: list[str]) -> Table:
    columns = [*key_columns, "episodes", "success rate [95 %]", "partial credit", "steps / optimal",
               "decision ms", "invalid outputs"]
    rows, raw = [], []
    for key, records in groups.items():
        s = summarize_scenes(records)
        low, high = s["success_ci95"]
        rows.append([*[label(part) if i == 0 else part for i, part in enumerate(key)], str(s["episodes"]),
                     f"{fmt(s['success_rate'], 3)} [{fmt(low, 2)}, {fmt(high, 2)}]", fmt(s["partial_credit"], 3),
                     fmt(s["steps_over_optimal"], 3), fmt(s["mean_decision_ms"], 0), str(s["invalid_llm_outputs"])])
        raw.append(s)
    return Table(name, title, caption, columns, rows, raw)


def _success_figure(cells: dict, families: list[str], folder: Path) -> Path:
    series: dict[str, list[float]] = {}
    colours, labels = {}, {}
    for (method, model, _family) in cells:
        name = f"{method}|{model}"
        if name in series:
            continue
        series[name] = [summarize_scenes(cells.get((method, model, family), []))["success_rate"] or 0.0
                        if cells.get((method, model, family)) else float("nan") for family in families]
        colours[name] = colour(method)
        labels[name] = label(method) + ("" if model == "-" else f" ({model})")
    figure, axis = plt.subplots(figsize=(8.5, 4.0))
    grouped_bars(axis, families, series, colours=colours, labels=labels)
    axis.set_ylim(0, 1.2)
    axis.set_ylabel("success rate")
    axis.set_title("Scene success rate by task family")
    axis.legend(loc="upper right", fontsize=8, ncol=2)
    return save(figure, folder / "scene_success_by_family.png")


def _paths_figure(rows: list[dict], family: str, folder: Path) -> Path | None:
    first: dict[tuple[str, str], dict] = {}
    for row in sorted(rows, key=lambda r: r["episode"]):
        if row["family"] == family:
            first.setdefault((row["method"], row["model"]), row)
    if not first:
        return None
    episode = min(r["episode"] for r in first.values())
    panels = [(key, row) for key, row in first.items() if row["episode"] == episode]
    figure, axes = plt.subplots(1, len(panels), figsize=(PATH_PANEL * len(panels), PATH_PANEL + 0.6),
                                squeeze=False)
    for axis, ((method, model), row) in zip(axes[0], panels, strict=True):
        positions = np.asarray(row["positions"], dtype=float)  # (T + 1, n, 2)
        for index, item in enumerate(row["objects"]):
            rgb = np.array(COLOR_RGB[item["color"]]) / 255.0
            moved = index in set(row["moved"]) and not np.allclose(positions[:, index], positions[0, index])
            axis.plot(positions[:, index, 0], positions[:, index, 1], "-", color=rgb, alpha=0.8 if moved else 0.2)
            axis.scatter(*positions[0, index], color=rgb, marker="o", s=30, alpha=0.5)
            axis.scatter(*positions[-1, index], color=rgb, marker="*" if moved else "o", s=110 if moved else 30)
            axis.annotate(item["id"].replace("_", " "), positions[-1, index], fontsize=6, alpha=0.8)
        axis.set_xlim(0, 800)
        axis.set_ylim(800, 0)  # image coordinates: y grows downward
        axis.set_aspect("equal")
        outcome = "success" if row["success"] else f"partial {row['partial_credit']:.2f}"
        axis.set_title(f"{label(method)}{'' if model == '-' else ' ' + model}\n{outcome}, {row['steps']} steps "
                       f"(optimal {row['optimal_steps']})", fontsize=8)
        axis.tick_params(labelsize=6)
    text = panels[0][1]["instruction"]
    figure.suptitle(f"{family}, episode {episode}: {text[:110]}", fontsize=8)
    return save(figure, folder / f"scene_paths_{family}.png")


def write_scene_report(directory: Path) -> ReportFiles:
    """Tables and figures of a scene sweep into ``directory/report/``; returns what was written."""
    store = ResultStore(Path(directory))
    rows = [row for row in store.records() if row.get("suite") == "scenes"]
    folder = Path(directory) / REPORT_DIR
    folder.mkdir(parents=True, exist_ok=True)
    cells = _cells(rows)
    families = list(dict.fromkeys(row["family"] for row in rows))
    overall: dict[tuple, list[dict]] = defaultdict(list)
    for (method, model, _family), records in cells.items():
        overall[method, model] += records
    tables = [
        _table("scene_families", "Scene results by family",
               "Per method, model and task family: success (every step held when it completed, and the ones no "
               "later step disturbs still hold at the end), partial credit (share of steps completed), mean steps "
               "of successful episodes over their optimal bound, mean time of one model decision.",
               cells, ["method", "model", "family"]),
        _table("scene_overall", "Scene results overall", "All families pooled.", overall, ["method", "model"]),
    ]
    table_files = {table.name: table.write(folder) for table in tables}
    figures = [_success_figure(cells, families, folder)]
    figures += [path for family in families if (path := _paths_figure(rows, family, folder)) is not None]
    index = folder / "report.md"
    lines = [f"# Scene sweep: {directory}", "", f"{len(rows)} episodes.", ""]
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
