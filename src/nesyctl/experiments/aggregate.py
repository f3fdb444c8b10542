"""From episode rows to the numbers of the paper's tables: per-cell summaries, relative improvement, ablation.

A *cell* is (method, model, relation). Relative improvement and the ablation are computed per model first
and then summarised as mean +- std across models (ddof=1), as the paper's Table 2 ("averaged across all
three language models"); with one model the std is 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from nesyctl import metrics
from nesyctl.experiments.grid import METHODS, NO_MODEL
from nesyctl.relations import RELATIONS

CellKey = tuple[str, str, str]  # (method, model, relation)
ALL_TASKS = "all"  # the row that pools every relation
LLM_ONLY, LLM_DL, DL_ONLY = "llm", "llm+dl", "dl"
RELATIVE_METRICS = ("delta_success", "step_reduction", "speedup", "speedup_all_episodes")


@dataclass
class Results:
    """The rows of a sweep, grouped by cell, with the method, model and relation orders for display."""

    records: list[dict[str, Any]]
    cells: dict[CellKey, list[dict[str, Any]]]
    methods: list[str]
    models: list[str]  # language models only (no NO_MODEL)
    relations: list[str]

    def cell(self, method: str, model: str, relation: str) -> list[dict[str, Any]]:
        return self.cells.get((method, model, relation), [])

    def method_records(self, method: str, relation: str | None = None) -> list[dict[str, Any]]:
        """Every episode of a method (pooled over models), optionally for one relation."""
        return [r for (m, _, rel), rows in self.cells.items() if m == method and relation in (None, rel)
                for r in rows]

    def models_of(self, method: str) -> list[str]:
        return [model for model in [NO_MODEL, *self.models]
                if any(key[0] == method and key[1] == model for key in self.cells)]


def group(records: Sequence[dict[str, Any]], model_order: Iterable[str] = ()) -> Results:
    cells: dict[CellKey, list[dict[str, Any]]] = {}
    for record in records:
        cells.setdefault((record["method"], record["model"], record["relation"]), []).append(record)
    for rows in cells.values():
        rows.sort(key=lambda r: int(r.get("episode", 0)))
    seen_models = list(dict.fromkeys(r["model"] for r in records if r["model"] != NO_MODEL))
    ordered = [m for m in model_order if m in seen_models] + [m for m in seen_models if m not in model_order]
    present_methods = {r["method"] for r in records}
    methods = [m for m in METHODS if m in present_methods] + sorted(present_methods - set(METHODS))
    present_relations = {r["relation"] for r in records}
    relations = [r for r in RELATIONS if r in present_relations]
    return Results(list(records), cells, methods, ordered, relations)


def cell_summaries(results: Results) -> list[dict[str, Any]]:
    """One row per cell, in Table 1 order: relation, then DL-only, then each model's methods."""
    rows = []
    for relation in results.relations:
        for model in [NO_MODEL, *results.models]:
            for method in results.methods:
                records = results.cell(method, model, relation)
                if records:
                    rows.append({"method": method, "model": model, "relation": relation,
                                 **metrics.summarize(records)})
    return rows


def relative_by_model(results: Results, relation: str) -> dict[str, dict[str, float]]:
    """Delta SR, rho and sigma of LLM+DL over LLM-only for each model that ran both on ``relation``."""
    out = {}
    for model in results.models:
        llm_dl, llm_only = results.cell(LLM_DL, model, relation), results.cell(LLM_ONLY, model, relation)
        if llm_dl and llm_only:
            out[model] = metrics.relative_improvement(llm_dl, llm_only)
    return out


def relative_improvement_rows(results: Results) -> list[dict[str, Any]]:
    """Table 2: per relation, mean and std across models of delta SR, step reduction (%) and speedups."""
    rows = []
    for relation in results.relations:
        by_model = relative_by_model(results, relation)
        if not by_model:
            continue
        row: dict[str, Any] = {"relation": relation, "models": len(by_model)}
        for name in RELATIVE_METRICS:
            row[name], row[f"{name}_std"] = metrics.mean_std(v[name] for v in by_model.values())
        rows.append(row)
    if rows:
        pooled: dict[str, Any] = {"relation": ALL_TASKS, "models": len(results.models)}
        every = [v for relation in results.relations for v in relative_by_model(results, relation).values()]
        for name in RELATIVE_METRICS:
            pooled[name], pooled[f"{name}_std"] = metrics.mean_std(v[name] for v in every)
        rows.append(pooled)
    return rows


def ablation_by_model(results: Results, relation: str) -> dict[str, dict[str, float]]:
    """Delta_symbolic and Delta_neural per model; a missing DL-only or LLM-only cell leaves that delta nan."""
    dl_only = results.cell(DL_ONLY, NO_MODEL, relation)
    out = {}
    for model in results.models:
        llm_dl = results.cell(LLM_DL, model, relation)
        if not llm_dl:
            continue
        llm_only = results.cell(LLM_ONLY, model, relation)
        nan = float("nan")
        out[model] = metrics.ablation(metrics.success_rate(llm_dl),
                                      metrics.success_rate(dl_only) if dl_only else nan,
                                      metrics.success_rate(llm_only) if llm_only else nan)
    return out


def ablation_rows(results: Results) -> list[dict[str, Any]]:
    """Paper Sec. 4.2.1 per relation (mean +- std across models) and over all configurations."""
    rows, every = [], []
    for relation in results.relations:
        by_model = ablation_by_model(results, relation)
        if not by_model:
            continue
        every.extend(by_model.values())
        row: dict[str, Any] = {"relation": relation, "models": len(by_model)}
        for name in ("delta_symbolic", "delta_neural"):
            row[name], row[f"{name}_std"] = metrics.mean_std(v[name] for v in by_model.values())
        rows.append(row)
    if rows:
        pooled: dict[str, Any] = {"relation": ALL_TASKS, "models": len(results.models)}
        for name in ("delta_symbolic", "delta_neural"):
            pooled[name], pooled[f"{name}_std"] = metrics.mean_std(v[name] for v in every)
        rows.append(pooled)
    return rows


def cost_rows(results: Results) -> list[dict[str, Any]]:
    """Per (method, model), pooled over relations: LLM calls, invalid outputs, decision and wall time."""
    rows = []
    for method in results.methods:
        for model in results.models_of(method):
            records = [r for relation in results.relations for r in results.cell(method, model, relation)]
            summary = metrics.summarize(records)
            rows.append({"method": method, "model": model, "episodes": summary["episodes"],
                         **{key: summary[key] for key in ("llm_calls_per_episode", "invalid_llm_outputs",
                                                          "mean_decision_ms", "mean_wall_ms", "mean_steps")}})
    return rows


def aggregated_by_method(results: Results, relation: str, method: str) -> dict[str, Any]:
    """A method on one relation, aggregated over models as the paper's Figs. 3-4: pooled SR with its Wilson
    interval, and AS as mean +- std of the per-model AS."""
    pooled = results.method_records(method, relation)
    per_model = [metrics.average_steps(results.cell(method, model, relation))
                 for model in results.models_of(method)]
    avg, avg_std = metrics.mean_std(per_model)
    lo, hi = metrics.success_ci95(pooled)
    return {"success_rate": metrics.success_rate(pooled), "ci95": (lo, hi), "avg_steps": avg,
            "avg_steps_std": avg_std, "episodes": len(pooled)}
