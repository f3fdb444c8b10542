"""The paper's tables (Table 1, Table 2, the ablation) and a cost table, each as Markdown, CSV and LaTeX.

A ``Table`` is a caption, column headers and rows of already formatted strings, so the three renderings show
exactly the same numbers. CSV files additionally carry the raw, unrounded values in extra columns for reuse.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nesyctl.experiments import aggregate
from nesyctl.experiments.grid import METHOD_LABELS

NA = "n/a"  # shown for an undefined value (AS without a success, speedup against AS 0)
_LATEX_SPECIAL = {"_": r"\_", "%": r"\%", "&": r"\&", "#": r"\#", "±": r"$\pm$", "Δ": r"$\Delta$",
                  "ρ": r"$\rho$", "σ": r"$\sigma$", "×": r"$\times$"}


@dataclass
class Table:
    name: str  # file stem
    title: str  # short heading in report.md
    caption: str
    columns: list[str]
    rows: list[list[str]]
    raw: list[dict[str, Any]] = field(default_factory=list)  # unformatted values for the CSV

    def to_markdown(self) -> str:
        lines = [f"| {' | '.join(self.columns)} |", f"|{'|'.join(' --- ' for _ in self.columns)}|"]
        lines += [f"| {' | '.join(row)} |" for row in self.rows]
        return "\n".join(lines) + "\n"

    def to_csv(self) -> str:
        buffer = io.StringIO()
        raw_keys = list(dict.fromkeys(key for row in self.raw for key in row))
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.columns + [f"raw_{key}" for key in raw_keys])
        for index, row in enumerate(self.rows):
            raw = self.raw[index] if index < len(self.raw) else {}
            writer.writerow(row + [_raw(raw.get(key)) for key in raw_keys])
        return buffer.getvalue()

    def to_latex(self) -> str:
        spec = "l" * 3 + "c" * (len(self.columns) - 3) if len(self.columns) > 3 else "l" * len(self.columns)
        body = [" & ".join(_latex(cell) for cell in row) + r" \\" for row in self.rows]
        return "\n".join([
            r"\begin{table}[t]", r"\centering", rf"\caption{{{_latex(self.caption)}}}",
            rf"\label{{tab:{self.name}}}", rf"\begin{{tabular}}{{{spec}}}", r"\hline",
            " & ".join(_latex(column) for column in self.columns) + r" \\", r"\hline", *body, r"\hline",
            r"\end{tabular}", r"\end{table}", ""])

    def write(self, folder: Path) -> dict[str, Path]:
        paths = {}
        for suffix, text in (("md", self.to_markdown()), ("csv", self.to_csv()), ("tex", self.to_latex())):
            paths[suffix] = folder / f"{self.name}.{suffix}"
            paths[suffix].write_text(text, encoding="utf-8")
        return paths


def _raw(value: Any) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    return str(list(value) if isinstance(value, tuple) else value)


def _latex(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(char, char) for char in str(text))


def fmt(value: float | None, digits: int = 2) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return NA
    return f"{value:.{digits}f}"


def fmt_pm(mean: float, std: float, digits: int = 2) -> str:
    return NA if math.isnan(mean) else f"{mean:.{digits}f} ± {std:.{digits}f}"


def _model_label(model: str) -> str:
    return "--" if model == aggregate.NO_MODEL else model


def main_results(results: aggregate.Results) -> Table:
    """Table 1: success rate (with its Wilson 95 % interval) and average steps per model, method and task."""
    rows, raw = [], []
    for cell in aggregate.cell_summaries(results):
        lo, hi = cell["success_ci95"]
        rows.append([_model_label(cell["model"]), METHOD_LABELS.get(cell["method"], cell["method"]),
                     cell["relation"], fmt(cell["success_rate"]), f"[{fmt(lo)}, {fmt(hi)}]",
                     fmt(cell["avg_steps"]), fmt(cell["mean_steps"]), fmt(cell["mean_optimal_steps"]),
                     fmt(cell["steps_over_optimal"]), str(cell["episodes"])])
        raw.append(cell)
    return Table("table1_main_results", "Table 1: success rate and average steps",
                 "Performance per control method and LLM: success rate (SR) with Wilson 95% interval, "
                 "average steps over successful episodes (AS), mean steps over all episodes, optimal bound "
                 "and the steps/optimal ratio.",
                 ["LLM Model", "Method", "Task", "Success Rate", "SR 95% CI", "Avg. Steps", "Mean Steps",
                  "Optimal", "Steps/Optimal", "N"], rows, raw)


def relative_improvement(results: aggregate.Results) -> Table:
    """Table 2: LLM+DL over LLM-only per task, mean ± std across models."""
    rows, raw = [], []
    for row in aggregate.relative_improvement_rows(results):
        rows.append([row["relation"], fmt_pm(row["delta_success"], row["delta_success_std"]),
                     fmt_pm(row["step_reduction"], row["step_reduction_std"], 1),
                     fmt_pm(row["speedup"], row["speedup_std"]),
                     fmt_pm(row["speedup_all_episodes"], row["speedup_all_episodes_std"]), str(row["models"])])
        raw.append(row)
    return Table("table2_relative_improvement", "Table 2: relative improvement of LLM+DL",
                 "Relative improvement of LLM+DL over LLM-only (mean ± std across models). Step reduction and "
                 "speedup use AS (successful episodes, as the paper); the last speedup uses mean steps over all "
                 "episodes, where a failure counts T.",
                 ["Task", "Δ Success", "Step Reduction (%)", "Speedup (×)", "Speedup, all episodes (×)",
                  "Models"], rows, raw)


def ablation(results: aggregate.Results) -> Table:
    rows, raw = [], []
    for row in aggregate.ablation_rows(results):
        rows.append([row["relation"], fmt_pm(row["delta_symbolic"], row["delta_symbolic_std"]),
                     fmt_pm(row["delta_neural"], row["delta_neural_std"]), str(row["models"])])
        raw.append(row)
    return Table("table3_ablation", "Ablation: component contribution",
                 "Ablation: Δsymbolic = SR(LLM+DL) - SR(DL-only), Δneural = SR(LLM+DL) - SR(LLM-only) "
                 "(mean ± std across models).",
                 ["Task", "Δ symbolic", "Δ neural", "Models"], rows, raw)


def cost(results: aggregate.Results) -> Table:
    """What the paper does not report: what each method costs per episode on this machine."""
    rows = [[METHOD_LABELS.get(row["method"], row["method"]), _model_label(row["model"]),
             str(row["episodes"]),
             fmt(row["llm_calls_per_episode"], 1), str(row["invalid_llm_outputs"]),
             fmt(row["mean_decision_ms"], 1), fmt(row["mean_wall_ms"], 1), fmt(row["mean_steps"], 1)]
            for row in aggregate.cost_rows(results)]
    return Table("table4_cost", "Cost per episode",
                 "Cost per episode on this machine, pooled over tasks: LLM calls, invalid LLM outputs "
                 "(total), mean decision latency and wall time.",
                 ["Method", "LLM Model", "N", "LLM calls / ep.", "Invalid outputs", "Decision (ms)",
                  "Wall (ms / ep.)", "Mean Steps"], rows, aggregate.cost_rows(results))


def all_tables(results: aggregate.Results) -> list[Table]:
    return [main_results(results), relative_improvement(results), ablation(results), cost(results)]
