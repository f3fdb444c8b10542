"""One baseline run (an algorithm, a world, a seed, a budget of env steps), trained in resumable chunks.

The run trains up to each of its checkpoint steps, then writes the model (and the replay buffer of the HER
agents), evaluates the model on the benchmark starts and appends the evaluation to ``curve.jsonl``. Every file
is written to a temporary name and moved into place (``os.replace``); a checkpoint counts once its row is in
``curve.jsonl``, so after ``kill -9`` the same command resumes from the last row, and files of a checkpoint
that never got its row are written again.

Resumed and uninterrupted runs train the same way: each chunk starts by seeding every generator from (seed,
step) and resetting the training envs (an off-policy agent's unfinished episode is closed as a time-out in its
buffer first), so where a run stops and starts again does not change what it learns.
"""

from __future__ import annotations

import fcntl
import math
import time
import warnings
from collections.abc import Callable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from nesyctl.baselines.algorithms import ALGORITHMS, ENVS, RECIPES, build_model, model_class, training_env
from nesyctl.baselines.evaluation import Evaluator, summary
from nesyctl.baselines.storage import read_json, read_jsonl, sha256, write_atomic, write_json, write_jsonl
from nesyctl.errors import ConfigError

FIRST_EVAL_FRACTION = 1 / 200  # the first checkpoint: this share of the budget (then geometric steps)
TRAINING_SEED_OFFSET = 1_000_000  # training envs start from other seeds than the benchmark's 0, 1, 2, ...


@dataclass(frozen=True)
class RunConfig:
    """Everything that decides a run's outcome; a folder holds one run and refuses another config."""

    algorithm: str  # one of ALGORITHMS
    env: str = "relation"  # "relation" (the paper's world) or "scene" (its one-step families)
    seed: int = 0
    budget: int = 100_000  # env steps of training
    evals: int = 25  # checkpoints, geometrically spaced from budget / 200 to budget
    episodes: int = 500  # benchmark episodes per task at each checkpoint
    eval_seed: int = 0  # benchmark episode i uses eval_seed + i
    delta_max: float = 100.0  # px per action unit

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(f"unknown algorithm {self.algorithm!r}; choose one of {', '.join(ALGORITHMS)}")
        if self.env not in ENVS:
            raise ConfigError(f"unknown env {self.env!r}; choose one of {', '.join(ENVS)}")
        for name in ("budget", "evals", "episodes"):
            if getattr(self, name) < 1:
                raise ConfigError(f"--{name} must be at least 1, got {getattr(self, name)}")
        if self.budget < RECIPES[self.algorithm].rollout_steps:
            raise ConfigError(f"--budget {self.budget} is below one {self.algorithm} rollout "
                              f"({RECIPES[self.algorithm].rollout_steps} env steps)")
        if self.seed < 0 or self.eval_seed < 0:
            raise ConfigError("seeds must be 0 or more")

    @property
    def name(self) -> str:
        return f"{self.algorithm}-seed{self.seed}"

    def checkpoints(self) -> list[int]:
        """The env steps at which the run is saved and evaluated (multiples of a PPO rollout; last = budget)."""
        unit = RECIPES[self.algorithm].rollout_steps
        first = max(unit, self.budget * FIRST_EVAL_FRACTION)
        points = np.geomspace(first, self.budget, self.evals) if self.evals > 1 else np.array([self.budget])
        return sorted({int(math.ceil(point / unit - 1e-9)) * unit for point in points})

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "recipe": RECIPES[self.algorithm].as_dict()}


@dataclass(frozen=True)
class Checkpoint:
    """What the caller hears after each checkpoint (for a progress line)."""

    run: str
    step: int
    final_step: int
    row: dict[str, Any]


def train_run(config: RunConfig, folder: Path, evaluator: Evaluator, manifest: dict[str, Any],
              on_checkpoint: Callable[[Checkpoint], None] | None = None) -> list[dict[str, Any]]:
    """Train (or resume, or skip, if complete) the run in ``folder``; returns its curve rows."""
    folder.mkdir(parents=True, exist_ok=True)
    with _locked(folder, config.name):
        _check_config(folder, config, manifest)
        for partial in folder.rglob(".*.partial"):  # a write that a kill interrupted
            partial.unlink()
        rows = read_jsonl(folder / "curve.jsonl")
        steps = config.checkpoints()
        if rows and rows[-1]["step"] >= steps[-1]:
            return rows
        import torch
        from stable_baselines3.common.logger import Logger

        torch.set_num_threads(1)
        vec_env = training_env(config.algorithm, config.env, config.delta_max)
        model = _resume(config, folder, rows[-1], vec_env) if rows else build_model(
            config.algorithm, vec_env, config.seed, config.budget)
        model.goal_task = {"env": config.env, "delta_max": config.delta_max, "algorithm": config.algorithm}
        model.set_logger(Logger(None, []))  # no log: SB3's default makes an empty /tmp/SB3-<time> folder per learn()
        cpu_s = rows[-1]["cpu_s"] if rows else 0.0
        for target in steps:
            if target <= model.num_timesteps:
                continue
            _reseed(model, config.seed, model.num_timesteps)
            started = time.process_time()
            model.learn(target - model.num_timesteps, reset_num_timesteps=False)
            cpu_s += time.process_time() - started
            rows.append(_checkpoint(config, folder, model, evaluator, cpu_s))
            write_jsonl(folder / "curve.jsonl", rows)  # the checkpoint counts from here
            _remove_stale(folder, model.num_timesteps)
            if on_checkpoint is not None:
                on_checkpoint(Checkpoint(config.name, model.num_timesteps, steps[-1], rows[-1]))
        vec_env.close()
        return rows


def _checkpoint(config: RunConfig, folder: Path, model, evaluator: Evaluator, cpu_s: float) -> dict[str, Any]:
    """Close the buffer's open episode, save model and buffer, evaluate: the new curve row."""
    step = model.num_timesteps
    model._last_obs = None  # the next chunk starts new episodes (see the module docstring)
    files = {"model": f"checkpoints/step_{step:09d}.zip"}
    replay = getattr(model, "replay_buffer", None)
    if replay is not None:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="The last trajectory in the replay buffer will be truncated")
            replay.truncate_last_trajectory()
        files["replay_buffer"] = f"replay_buffer_step_{step:09d}.pkl"
    write_atomic(folder / files["model"], model.save)
    if replay is not None:
        write_atomic(folder / files["replay_buffer"], model.save_replay_buffer)
    started = time.process_time()
    rows = evaluator.run(model)
    result = summary(rows)
    if step >= config.checkpoints()[-1]:
        write_jsonl(folder / "episodes.jsonl", rows)
    return {"step": step, "cpu_s": round(cpu_s, 3), "eval_cpu_s": round(time.process_time() - started, 3),
            **result, "files": files, "sha256": {key: sha256(folder / path) for key, path in files.items()}}


def _resume(config: RunConfig, folder: Path, row: dict[str, Any], vec_env):
    """The model (and buffer) of the last counted checkpoint, checked against the checksums its row recorded."""
    for key, path in row["files"].items():
        if not (folder / path).is_file() or sha256(folder / path) != row["sha256"][key]:
            raise ConfigError(f"{folder / path} is missing or does not match its checksum in curve.jsonl; "
                              f"delete {folder} to train run {config.name} again")
    model = model_class(config.algorithm).load(folder / row["files"]["model"], env=vec_env, device="cpu")
    if "replay_buffer" in row["files"]:
        model.load_replay_buffer(folder / row["files"]["replay_buffer"])
    return model


def _reseed(model, seed: int, step: int) -> None:
    """Seed python, numpy, torch, the action space and the training envs from (seed, step)."""
    derived = int(np.random.SeedSequence([seed, step]).generate_state(1)[0]) % (2**31 - TRAINING_SEED_OFFSET)
    model.set_random_seed(derived)
    model.env.seed(TRAINING_SEED_OFFSET + derived)
    model._last_obs = None


def _remove_stale(folder: Path, step: int) -> None:
    """Buffers of earlier checkpoints (only the last is needed to resume) and files of uncounted ones."""
    for path in folder.glob("replay_buffer_step_*.pkl"):
        if int(path.stem.rsplit("_", 1)[1]) != step:
            path.unlink()
    for path in (folder / "checkpoints").glob("step_*.zip"):
        if int(path.stem.rsplit("_", 1)[1]) > step:
            path.unlink()


def _check_config(folder: Path, config: RunConfig, manifest: dict[str, Any]) -> None:
    path = folder / "config.json"
    stored = read_json(path)
    if stored is not None and stored["config"] != config.as_dict():
        changed = sorted(key for key in config.as_dict() if stored["config"].get(key) != config.as_dict()[key])
        raise ConfigError(f"{folder} holds run {config.name} with another {', '.join(changed)}; pass the same "
                          "flags to resume it, or another --out")
    entry = {"started": manifest["created"], "command_line": manifest["command_line"]}
    if stored is None:
        write_json(path, {"config": config.as_dict(), "manifest": manifest, "sessions": [entry]})
    else:
        write_json(path, {**stored, "sessions": [*stored.get("sessions", []), entry]})


class _locked:
    """An exclusive lock on a run folder for this process (released by the kernel if it dies)."""

    def __init__(self, folder: Path, name: str) -> None:
        self.path, self.name, self.handle = folder / ".lock", name, None

    def __enter__(self) -> None:
        self.handle = self.path.open("w")
        try:
            fcntl.flock(self.handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self.handle.close()
            raise ConfigError(f"run {self.name} in {self.path.parent} is being trained by another process; "
                              "wait for it to finish or use another --out") from None

    def __exit__(self, *exc: object) -> None:
        fcntl.flock(self.handle, fcntl.LOCK_UN)
        self.handle.close()


def load_curve(folder: Path) -> tuple[dict[str, Any] | None, list[dict[str, Any]]]:
    """A run folder's config (None if absent) and its counted curve rows."""
    stored = read_json(folder / "config.json")
    return (stored["config"] if stored else None), read_jsonl(folder / "curve.jsonl")


__all__ = ["Checkpoint", "RunConfig", "load_curve", "train_run"]
