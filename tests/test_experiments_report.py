"""The report from a small hand-made results folder: every table and figure file, and the right numbers."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from nesyctl import relations as rel
from nesyctl.experiments import aggregate, provenance
from nesyctl.experiments.grid import NO_MODEL, SweepConfig
from nesyctl.experiments.report import write_report
from nesyctl.experiments.store import open_store

pytestmark = pytest.mark.slow  # matplotlib draws 14 figures: about 10 s

MODELS = ("model-a", "model-b")
EPISODES = 4
HORIZON = 20
DELTA_MAX = 100.0
CONFIG = SweepConfig(models=MODELS, methods=("dl", "llm", "llm+dl"), episodes=EPISODES, horizon=HORIZON,
                     delta_max=DELTA_MAX)
EXPECTED_FIGURES = {
    "success_by_task_agg.png", "avg_steps_agg.png", "speedup_task.png", "success_by_task_model.png",
    "avg_steps_by_model.png", "speedup_delta_sr_by_model.png", "cost_per_method.png", "success_ci95.png",
    "convergence_norm_all.png", "trajectories.png", *(f"convergence_norm_{r}.png" for r in rel.RELATIONS)}
EXPECTED_TABLES = ("table1_main_results", "table2_relative_improvement", "table3_ablation", "table4_cost")


def fake_record(method: str, model: str, relation: str, index: int, step_px: float, fail: bool) -> dict:
    """A plausible episode row built with the real geometry: red moves ``step_px`` a step towards the goal
    (or stalls half-way when ``fail``), as a fake stands in for a rollout in these report tests."""
    rng = np.random.default_rng(index)
    state = rng.uniform(300.0, 500.0, size=4)
    axis, sign = rel.axis_and_sign(relation)
    state[axis] = state[2 + axis] - sign * rng.uniform(0.0, 200.0)  # on the wrong side: d(s_0) >= m
    d0 = rel.distance_to_goal(state, relation)
    trajectory, distances = [state[:2].tolist()], [d0]
    steps = 0
    while distances[-1] > 0 and steps < HORIZON:
        move = 0.0 if fail and distances[-1] < d0 / 2 else min(step_px, distances[-1])
        state[axis] += sign * move
        steps += 1
        trajectory.append(state[:2].tolist())
        distances.append(rel.distance_to_goal(state, relation))
    calls = steps if method != "dl" else 0
    return {"method": method, "model": model, "relation": relation, "phrasing": "canonical", "episode": index,
            "instruction": rel.CANONICAL_INSTRUCTIONS[relation], "seed": index, "preset": "benchmark",
            "delta_max": DELTA_MAX, "horizon": HORIZON, "start_state": trajectory[0] + state[2:].tolist(),
            "feasible": True, "initially_satisfied": False,
            "optimal_steps": math.ceil(d0 / DELTA_MAX), "success": distances[-1] == 0, "steps": steps,
            "distances": distances, "normalized_distances": [d / (d0 + rel.EPSILON) for d in distances],
            "trajectory": trajectory, "actions": [], "llm_calls": calls, "invalid_llm_outputs": 0,
            "decision_ms": [100.0] * calls, "relations": [relation] * calls, "wall_ms": 5.0 + 110.0 * calls}


def fake_rows() -> list[dict]:
    """DL-only and LLM+DL take 100 px steps and always succeed; LLM-only takes 25 px steps and model-b's
    LLM-only fails its first two episodes per task, so delta SR and the speedup are known in advance."""
    rows = []
    for relation in rel.RELATIONS:
        for index in range(EPISODES):
            rows.append(fake_record("dl", NO_MODEL, relation, index, DELTA_MAX, fail=False))
            for model in MODELS:
                rows.append(fake_record("llm+dl", model, relation, index, DELTA_MAX, fail=False))
                fail = model == "model-b" and index < 2
                rows.append(fake_record("llm", model, relation, index, DELTA_MAX / 4, fail=fail))
    return rows


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    store = open_store(folder, CONFIG, provenance.build_manifest(CONFIG.as_dict(), ["nesyctl", "reproduce"]))
    for row in fake_rows():
        store.append(row)
    store.append_error({"method": "llm", "model": "model-c", "relation": "above", "stage": "load",
                        "episodes_missing": EPISODES, "error": "ModelNotFoundError: no model-c"})
    return folder, write_report(folder)


def test_every_table_is_written_in_three_formats(report):
    folder, files = report
    for name in EXPECTED_TABLES:
        for suffix in ("md", "csv", "tex"):
            path = folder / "report" / f"{name}.{suffix}"
            assert path.stat().st_size > 0, path
    assert set(files.tables) == set(EXPECTED_TABLES)


def test_every_figure_is_a_png(report):
    folder, files = report
    assert {path.name for path in files.figures} == EXPECTED_FIGURES
    for path in files.figures:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_report_md_states_the_setting_and_links_everything(report):
    folder, files = report
    text = files.index.read_text()
    for fact in (f"delta_max: {DELTA_MAX}", f"horizon T: {HORIZON}", "preset: benchmark",
                 "phrasing: canonical", f"episodes per cell: {EPISODES}", "model-a, model-b", "cores",
                 "total wall time"):
        assert fact in text, fact
    table_files = {f"{table}.{suffix}" for table in EXPECTED_TABLES for suffix in ("md", "csv", "tex")}
    for name in EXPECTED_FIGURES | table_files:
        assert f"({name})" in text, name
    assert "no model-c" in text  # the failed cell is reported


def test_table1_holds_success_and_average_steps_per_cell(report):
    folder, _ = report
    with (folder / "report" / "table1_main_results.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4 * (1 + 2 * len(MODELS))  # per task: DL-only once, two methods per model
    failing = [r for r in rows if r["LLM Model"] == "model-b" and r["Method"] == "LLM-only"]
    assert {r["Success Rate"] for r in failing} == {"0.50"}
    dl = [r for r in rows if r["Method"] == "DL-only"]
    assert {r["LLM Model"] for r in dl} == {"--"}
    assert all(r["Success Rate"] == "1.00" for r in dl)


def test_table2_matches_hand_computed_improvement(report):
    folder, _ = report
    records = [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]
    results = aggregate.group(records, MODELS)
    by_model = aggregate.relative_by_model(results, "right_of")
    # model-b's LLM-only succeeds in 2 of 4: delta SR 0.5; model-a's in all: 0
    assert by_model["model-a"]["delta_success"] == pytest.approx(0.0)
    assert by_model["model-b"]["delta_success"] == pytest.approx(0.5)
    steps = {method: [r["steps"] for r in results.cell(method, "model-a", "right_of")]
             for method in ("llm", "llm+dl")}
    expected_speedup = np.mean(steps["llm"]) / np.mean(steps["llm+dl"])  # all of model-a's episodes succeed
    assert expected_speedup > 1.5  # 25 px against 100 px steps
    assert by_model["model-a"]["speedup"] == pytest.approx(expected_speedup)
    assert by_model["model-a"]["step_reduction"] == pytest.approx(100.0 * (1 - 1 / expected_speedup))
    # model-b's failures count T steps in the all-episodes speedup, not in the paper's AS-based one
    steps_b = {method: [r["steps"] for r in results.cell(method, "model-b", "right_of")]
               for method in ("llm", "llm+dl")}
    assert by_model["model-b"]["speedup_all_episodes"] == pytest.approx(np.mean(steps_b["llm"])
                                                                         / np.mean(steps_b["llm+dl"]))
    table2 = (folder / "report" / "table2_relative_improvement.md").read_text()
    assert "| right_of | 0.25 ± 0.35 |" in table2 and "Speedup, all episodes" in table2


def test_ablation_pools_all_configurations(report):
    folder, _ = report
    text = (folder / "report" / "table3_ablation.md").read_text()
    # LLM+DL and DL-only always succeed: delta_symbolic 0; delta_neural 0 (model-a) and 0.5 (model-b) on
    # each of 4 tasks: the 8 values 0,0,0,0,.5,.5,.5,.5 have mean 0.25 and std sqrt(8 * 0.0625 / 7) = 0.27
    assert "| all | 0.00 ± 0.00 | 0.25 ± 0.27 | 2 |" in text


def test_latex_escapes_underscores(report):
    folder, _ = report
    tex = (folder / "report" / "table1_main_results.tex").read_text()
    assert r"right\_of" in tex and r"\begin{tabular}" in tex


def test_the_report_animates_one_episode_per_method(report):
    from PIL import Image

    folder, files = report
    assert {a.path.name for a in files.animations} == {"episode_dl.gif", "episode_llm.gif", "episode_llm_dl.gif"}
    rows = [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]
    text = files.index.read_text()
    for animation in files.animations:
        method = {"episode_dl.gif": "dl", "episode_llm.gif": "llm", "episode_llm_dl.gif": "llm+dl"}[animation.path.name]
        first = next(r for r in rows if r["method"] == method and r["relation"] == "right_of" and r["episode"] == 0
                     and r["model"] in ("-", MODELS[0]))
        assert Image.open(animation.path).n_frames == first["steps"] + 1
        assert f"({animation.path.name})" in text and animation.caption in text
