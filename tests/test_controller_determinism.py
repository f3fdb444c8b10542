"""`nesyctl train` gives the same bytes whatever instruction sets the CPU offers (its kernels are pinned).

Each run is a real child process (the pins must be set before torch starts), under a different cap on the
instruction sets MKL may use; without the pins, PyTorch and MKL would pick other kernels and round otherwise.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # two short trainings in child processes

SRC = Path(__file__).resolve().parents[1] / "src"
SMALL = ["--samples", "16384", "--epochs", "3", "--batch-size", "1024", "--json"]


def _train(out: Path, **env: str) -> dict:
    done = subprocess.run([sys.executable, "-m", "nesyctl", "train", "--out", str(out), *SMALL],
                          capture_output=True, text=True, timeout=600,
                          env={**os.environ, "PYTHONPATH": str(SRC), **env})
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_training_is_bit_identical_under_two_cpu_capabilities(tmp_path):
    avx2 = _train(tmp_path / "avx2.npz", MKL_ENABLE_INSTRUCTIONS="AVX2", ATEN_CPU_CAPABILITY="avx2")
    sse = _train(tmp_path / "sse.npz", MKL_ENABLE_INSTRUCTIONS="SSE4_2", ATEN_CPU_CAPABILITY="default")
    assert avx2["kernels_pinned"] and sse["kernels_pinned"]
    assert avx2["sha256"] == sse["sha256"]
    assert (tmp_path / "avx2.npz").read_bytes() == (tmp_path / "sse.npz").read_bytes()


def test_scene_controller_training_is_bit_identical_too(tmp_path):
    small = ["--env", "scene", "--samples", "8192", "--epochs", "2", "--hidden", "64,64"]

    def train(out: Path, **env: str) -> dict:
        done = subprocess.run([sys.executable, "-m", "nesyctl", "train", "--out", str(out), *small, "--json"],
                              capture_output=True, text=True, timeout=600,
                              env={**os.environ, "PYTHONPATH": str(SRC), **env})
        assert done.returncode == 0, done.stderr[-2000:]
        return json.loads(done.stdout.strip().splitlines()[-1])

    first = train(tmp_path / "a.npz", MKL_ENABLE_INSTRUCTIONS="AVX2")
    second = train(tmp_path / "b.npz", MKL_ENABLE_INSTRUCTIONS="SSE4_2")
    assert first["kernels_pinned"] and first["sha256"] == second["sha256"]
