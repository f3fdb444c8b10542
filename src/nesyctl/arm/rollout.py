"""One arm episode of any arm policy, recorded step by step, and the summary of many.

The record has the scene world's fields (so the scene world's summaries, tables and figures read it: positions
are board px) and the arm's own: why it failed, what was displaced or fell, simulated time, and how far the
policy's view of the objects was from the truth (``reading_error_mm``; 0 unless it sees through the camera).
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.table import to_board
from nesyctl.scenes.rollout import note_decisions, summarize_scenes
from nesyctl.wrappers.base import TRUE_STATE_KEY

PHYSICAL_FAILURES = ("missed_grasp", "drop", "collision", "timeout")  # what the monitor saw (nesyctl.arm.monitor)
READING_FAILURES = ("no_program", "wrong_program")  # a language model's program: none, or not the one asked for
FAILURES = PHYSICAL_FAILURES + READING_FAILURES


@dataclass
class ArmEpisodeRecord:
    method: str
    model: str
    family: str
    instruction: str
    seed: int
    objects: list[dict]
    program: dict
    start_positions: list[list[float]]  # board px
    feasible: bool
    optimal_steps: int | None
    success: bool = False
    steps: int = 0
    partial_credit: float = 0.0
    completed: list[bool] = field(default_factory=list)
    failure: str | None = None
    displaced: list[str] = field(default_factory=list)
    fallen: list[str] = field(default_factory=list)
    knocked_off: bool = False  # an object left the table
    distances: list[float] = field(default_factory=list)  # board px to the active step's goal, t = 0 .. steps
    positions: list[list[list[float]]] = field(default_factory=list)  # board px of every object, t = 0 .. steps
    gripper: list[list[float]] = field(default_factory=list)  # the grip site, table metres, t = 0 .. steps
    parse: str = ""
    decided_program: str | None = None
    reason: str = ""
    llm_calls: int = 0
    invalid_llm_outputs: int = 0
    decision_ms: list[float] = field(default_factory=list)
    relations: list[str] = field(default_factory=list)
    sim_time_s: float = 0.0
    wall_ms: float = 0.0
    reading_error_mm: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _true_positions(observation: dict, info: dict, count: int) -> np.ndarray:
    truth = info.get(TRUE_STATE_KEY, observation)
    return np.asarray(truth["positions"], dtype=np.float64)[:count].copy()


def _reading_error_mm(observation: dict, true: np.ndarray) -> float:
    seen = np.asarray(observation["positions"], dtype=np.float64)[: len(true)]
    return float(np.mean(np.linalg.norm(seen - true, axis=1))) * 1000.0


def run_arm_episode(env: gym.Env, policy: Any, seed: int, options: dict[str, Any] | None = None,
                    on_step: Any = None) -> ArmEpisodeRecord:
    """Play one episode; ``on_step(env)``, if given, is called after reset and after every step (frames)."""
    started = time.perf_counter()
    observation, info = env.reset(seed=seed, options=options)
    count = len(info["objects"])
    true = _true_positions(observation, info, count)
    errors = [_reading_error_mm(observation, true)]
    record = ArmEpisodeRecord(
        method=policy.name, model=getattr(policy, "model_spec", "-"), family=info["family"],
        instruction=info["instruction"], seed=seed, objects=info["objects"], program=_plain(info["program"]),
        start_positions=to_board(true).tolist(), feasible=info["feasible"], optimal_steps=info["optimal_steps"])
    _note(record, info, true, observation)
    policy.reset({key: value for key, value in info.items() if key != TRUE_STATE_KEY})
    if on_step is not None:
        on_step(env)
    while True:
        observation, _, terminated, truncated, info = env.step(policy.act(observation))
        true = _true_positions(observation, info, count)
        errors.append(_reading_error_mm(observation, true))
        record.steps += 1
        _note(record, info, true, observation)
        if on_step is not None:
            on_step(env)
        if terminated or truncated:
            break
    record.success, record.partial_credit = bool(info["success"]), float(info["partial_credit"])
    record.completed, record.failure = list(info["completed"]), info["failure"]
    record.displaced, record.fallen = list(info["displaced"]), list(info["fallen"])
    record.knocked_off = bool(np.any(true[:, 2] < -c.OFF_TABLE_DROP_M))
    record.sim_time_s, record.reading_error_mm = float(info["sim_time_s"]), float(np.mean(errors))
    record = note_decisions(record, policy, started)
    if not record.success:  # a failure that began in the reading is named for it (a policy of one's own: no hook)
        record.failure = getattr(policy, "reading_failure", lambda _: None)(env.unwrapped.program) or record.failure
    return record


def _note(record: ArmEpisodeRecord, info: dict, true: np.ndarray, observation: dict) -> None:
    record.distances.append(round(float(info["distance"]), 2))
    record.positions.append(np.round(to_board(true), 2).tolist())
    record.gripper.append(np.round(np.asarray(observation["gripper"][:3], dtype=float), 5).tolist())


def _plain(program: dict) -> dict:
    return {"steps": [dict(step) for step in program["steps"]]}


def summarize_arm(records: list[dict]) -> dict[str, Any]:
    """The scene world's summary (success, partial credit, steps, decisions) plus the arm's: failure causes,
    the share of episodes that knocked an object off the table, simulated and wall time."""
    summary = summarize_scenes(records)
    if not records:
        return summary
    causes = Counter(r["failure"] for r in records if not r["success"])
    summary.update(
        failures={cause: causes.get(cause, 0) for cause in FAILURES},
        knocked_off_rate=float(np.mean([r["knocked_off"] for r in records])),
        mean_env_steps=float(np.mean([r["steps"] for r in records])),
        mean_wall_s=float(np.mean([r["wall_ms"] for r in records]) / 1000.0),
        mean_sim_time_s=float(np.mean([r["sim_time_s"] for r in records])),
        mean_reading_error_mm=float(np.mean([r["reading_error_mm"] for r in records])))
    return summary
