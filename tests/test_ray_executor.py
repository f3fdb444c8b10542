"""The Ray executor on a real local Ray instance (``ray.init(num_cpus=2)``) and the real embedded model: the
same rows as the local executor, a driver killed with ``kill -9`` mid-sweep resumed with nothing lost, and an
unreachable cluster refused in one line."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from killing import kill_after_rows

from nesyctl.experiments.grid import SweepConfig, record_key
from nesyctl.experiments.runner import run_sweep
from nesyctl.experiments.store import RESULTS, ResultStore

ray = pytest.importorskip("ray")

SRC = Path(__file__).resolve().parents[1] / "src"
QUICK = ["--models", "gemma3-270m-nesy", "--methods", "dl,llm+dl", "--tasks", "right_of,below",
         "--episodes", "4", "--no-report"]
KILL_AFTER_ROWS = 9  # the DL rows and one LLM+DL row: the driver dies mid-cell
TIMEOUT_S = 300.0
POLL_S = 0.1
DETERMINISTIC = ("method", "model", "relation", "episode", "seed", "start_state", "success", "steps",
                 "trajectory", "actions", "relations", "llm_calls")


def _rows(folder: Path) -> dict[tuple, dict]:
    return {record_key(row): {k: row[k] for k in DETERMINISTIC} for row in ResultStore(folder).records()}


def _cli(*args: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nesyctl", *args], capture_output=True, text=True, env=env,
                          timeout=TIMEOUT_S, check=False)


@pytest.fixture()
def ray_env():
    """Environment for a CLI run whose local Ray instance lives in its own short temp folder; its processes
    are stopped afterwards (a driver killed with -9 leaves Ray's agent processes behind)."""
    folder = tempfile.mkdtemp(prefix="nr", dir="/tmp")  # unix socket paths must stay short
    yield {**os.environ, "PYTHONPATH": str(SRC), "RAY_TMPDIR": folder}
    subprocess.run(["pkill", "-9", "-f", folder], check=False)
    shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
def test_ray_executor_gives_the_local_executors_rows(tmp_path):
    config = SweepConfig(models=("gemma3-270m-nesy",), methods=("dl", "llm+dl", "llm"),
                         relations=("right_of", "below"), episodes=3)
    local = run_sweep(config, tmp_path / "local")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        remote = run_sweep(config, tmp_path / "ray", executor="ray")
    finally:
        ray.shutdown()
    assert local.ran == remote.ran == 3 * 2 * 3 and not remote.failed_cells
    assert _rows(tmp_path / "local") == _rows(tmp_path / "ray")
    manifest = ResultStore(tmp_path / "ray").manifest()
    assert manifest["runs"][-1]["executor"] == "ray" and "gemma3-270m-nesy" in manifest["models"]


@pytest.mark.slow
def test_a_killed_ray_driver_resumes_with_nothing_lost(tmp_path, ray_env):
    reference, resumed = tmp_path / "reference", tmp_path / "resumed"
    assert _cli("reproduce", *QUICK, "--out", str(reference), env=ray_env).returncode == 0
    results = resumed / RESULTS
    killed = kill_after_rows([sys.executable, "-m", "nesyctl", "reproduce", *QUICK, "--executor", "ray", "--out",
                              str(resumed)], results, KILL_AFTER_ROWS, ray_env, TIMEOUT_S)
    assert KILL_AFTER_ROWS <= killed < 2 * 2 * 4

    again = _cli("reproduce", *QUICK, "--executor", "ray", "--out", str(resumed), env=ray_env)
    assert again.returncode == 0, again.stderr
    assert f"{2 * 2 * 4 - killed} episodes run, {killed} already saved" in again.stdout
    lines = results.read_text().splitlines()
    assert len({record_key(json.loads(line)) for line in lines}) == len(lines) == 2 * 2 * 4
    assert _rows(resumed) == _rows(reference)


def test_an_unreachable_cluster_is_refused_in_one_line(tmp_path, ray_env):
    result = _cli("reproduce", *QUICK, "--executor", "ray", "--address", "127.0.0.1:9",
                  "--out", str(tmp_path / "sweep"), env=ray_env)
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "cannot reach a Ray cluster at 127.0.0.1:9" in result.stderr
    assert not (tmp_path / "sweep" / RESULTS).exists()
