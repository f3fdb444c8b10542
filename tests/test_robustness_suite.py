"""The robustness suite: its plan, a real quick run resumed after kill -9 without a duplicated row, the LLM
cells with faults and filters, and its report through `nesyctl report`; the paper's suite is untouched."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from nesyctl.errors import ConfigError
from nesyctl.experiments.robustness import RobustnessConfig, arms, cells, episodes, robustness_key
from nesyctl.experiments.robustness_runner import run_robustness
from nesyctl.experiments.store import MANIFEST, RESULTS, ResultStore

SRC = Path(__file__).resolve().parents[1] / "src"
DETERMINISTIC_FIELDS = ("method", "model", "condition", "episode", "seed", "relation", "start_state", "success",
                        "steps", "distances", "trajectory", "actions", "relations", "reading_error_px",
                        "estimate_error_px", "dropped_frames", "faults_injected")
KILL_AFTER_ROWS = 30
TIMEOUT_S = 300.0
DL_QUICK = ("reproduce", "--suite", "robustness", "--quick", "--methods", "dl")


def cli(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    result = subprocess.run([sys.executable, "-m", "nesyctl", *args], capture_output=True, text=True, env=env,
                            timeout=TIMEOUT_S, check=False)
    if check and result.returncode != 0:
        raise AssertionError(f"nesyctl {' '.join(args)} exited {result.returncode}: {result.stderr}")
    return result


def rows_of(folder: Path) -> list[tuple]:
    rows = [json.loads(line) for line in (folder / RESULTS).read_text().splitlines()]
    return sorted(tuple(json.dumps(row[name], sort_keys=True) for name in DETERMINISTIC_FIELDS) for row in rows)


def test_the_plan_pairs_starts_and_runs_a_shared_condition_once():
    config = RobustnessConfig()
    plan = episodes(config)
    assert len({episode.key for episode in plan}) == len(plan)
    noise_10 = [p.condition for arm in arms(config) if arm.name == "noise" for p in arm.points if p.x == 10.0]
    dropout_0 = [p.condition for arm in arms(config) if arm.name == "dropout" for p in arm.points if p.x == 0.0]
    assert set(noise_10) >= set(dropout_0)  # sigma 10 of the noise arm is dropout 0 of the dropout arm
    starts = {(e.method, e.condition.key, e.index): (e.seed, e.relation) for e in plan}
    assert len({value for key, value in starts.items() if key[2] == 3}) == 1  # episode 3: one start everywhere
    assert [method for method, _, _ in cells(config)][0] == "dl" and cells(config)[-1][0] == "llm"
    with pytest.raises(ConfigError, match="bad method list"):
        RobustnessConfig(methods=("dl", "rule+dl"))


@pytest.mark.slow
def test_a_quick_run_killed_mid_way_resumes_without_duplicating_rows(tmp_path):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    cli(*DL_QUICK, "--out", str(whole), "--no-report")
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    process = subprocess.Popen([sys.executable, "-m", "nesyctl", *DL_QUICK, "--out", str(killed), "--no-report"],
                               env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + TIMEOUT_S
    results = killed / RESULTS
    while not (results.exists() and results.read_text().count("\n") >= KILL_AFTER_ROWS):
        assert process.poll() is None and time.monotonic() < deadline, "the run ended before it could be killed"
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait()
    partial = len(ResultStore(killed, key=robustness_key).records())
    assert KILL_AFTER_ROWS <= partial < len(rows_of(whole))
    resumed = cli(*DL_QUICK, "--out", str(killed), "--no-report")
    assert f"{partial} already saved" in resumed.stdout
    assert rows_of(killed) == rows_of(whole)  # every row once, and the same rows as an uninterrupted run
    again = cli(*DL_QUICK, "--out", str(killed), "--no-report")
    assert f"0 episodes run, {len(rows_of(whole))} already saved" in again.stdout
    assert len(json.loads((killed / MANIFEST).read_text())["runs"]) == 3


@pytest.mark.slow
def test_llm_cells_with_faults_filters_and_pixels_then_the_report(tmp_path):
    config = RobustnessConfig.quick(methods=("dl", "llm+dl"), dl_episodes=2, llm_dl_episodes=1,
                                    noise_levels=(10.0,), dropout_levels=(0.0,), fault_rates=(0.0, 0.5),
                                    pixel_noise_levels=(20.0,))
    outcome = run_robustness(config, tmp_path, command_line=["test"])
    rows = ResultStore(tmp_path, key=robustness_key).records()
    assert outcome.ran == len(rows) == len(episodes(config)) and not outcome.failed_cells
    faulty = [row for row in rows if row["fault_rate"] == 0.5]
    assert faulty and sum(sum(row["faults_injected"].values()) for row in faulty) > 0
    kalman = [row for row in rows if row["filter"] == "kalman" and row["obs"] == "state"]
    assert all(row["estimate_error_px"] < row["reading_error_px"] + 5.0 for row in kalman)
    pixels = [row for row in rows if row["obs"] == "pixels"]
    assert pixels and all(row["reading_error_px"] < 3.0 for row in pixels)
    assert json.loads((tmp_path / MANIFEST).read_text())["suite"] == "robustness"
    report = cli("report", str(tmp_path))
    assert re.search(r"\d+ tables, \d+ figures and \d+ animations", report.stdout), report.stdout
    text = (tmp_path / "report" / "report.md").read_text()
    for arm in arms(config):
        assert f"## {arm.title}" in text and (tmp_path / "report" / f"robustness_{arm.name}.png").exists()
    assert "## Where each method breaks" in text


def test_the_robustness_suite_refuses_what_it_does_not_run(tmp_path):
    result = cli("reproduce", "--suite", "robustness", "--phrasing", "varied", "--out", str(tmp_path / "x"),
                 check=False)
    assert result.returncode == 2 and result.stderr.startswith("nesyctl: error: --phrasing varied")
    result = cli("reproduce", "--suite", "robustness", "--methods", "dl,rule+dl", "--out", str(tmp_path / "y"),
                 check=False)
    assert result.returncode == 2 and "drop rule+dl" in result.stderr


def test_a_folder_grows_with_more_levels_and_episodes_but_refuses_other_changes(tmp_path):
    small = RobustnessConfig.quick(methods=("dl",), dl_episodes=3, noise_levels=(0.0,), dropout_levels=(0.0,),
                                   pixel_noise_levels=(0.0,))
    first = run_robustness(small, tmp_path, command_line=["test"])
    before = (tmp_path / RESULTS).read_text()
    grown = RobustnessConfig.quick(methods=("dl",), dl_episodes=4, noise_levels=(0.0, 20.0), dropout_levels=(0.0,),
                                   pixel_noise_levels=(0.0,))
    second = run_robustness(grown, tmp_path, command_line=["test"])
    assert second.skipped == first.ran and second.ran == len(episodes(grown)) - first.ran
    assert (tmp_path / RESULTS).read_text().startswith(before)  # the saved rows are kept as they were
    manifest = json.loads((tmp_path / MANIFEST).read_text())
    assert manifest["config"] == grown.as_dict() and manifest["grown"][0]["previous_config"] == small.as_dict()
    with pytest.raises(ConfigError, match="different config"):
        run_robustness(RobustnessConfig.quick(methods=("dl",), dl_episodes=4, noise_levels=(0.0, 20.0),
                                              dropout_levels=(0.0,), pixel_noise_levels=(0.0,), seed=1), tmp_path)
    with pytest.raises(ConfigError, match="different config"):  # fewer episodes is not growth
        run_robustness(small, tmp_path)
