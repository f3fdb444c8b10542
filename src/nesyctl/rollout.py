"""The closed loop of Algorithm 1: run one episode of any policy and record every step."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from nesyctl.policies.base import Policy
from nesyctl.wrappers.base import TRUE_STATE_KEY


@dataclass
class EpisodeRecord:
    """Everything about one episode; `as_dict()` is one line of a results file."""

    method: str
    model: str
    relation: str
    instruction: str
    seed: int
    preset: str
    delta_max: float
    horizon: int
    start_state: list[float]
    feasible: bool
    initially_satisfied: bool
    optimal_steps: int | None
    success: bool = False
    steps: int = 0
    distances: list[float] = field(default_factory=list)  # d(s_t), t = 0 .. steps
    normalized_distances: list[float] = field(default_factory=list)
    trajectory: list[list[float]] = field(default_factory=list)  # red marker (x_r, y_r), t = 0 .. steps
    actions: list[list[float]] = field(default_factory=list)  # displacements in px
    llm_calls: int = 0
    invalid_llm_outputs: int = 0
    decision_ms: list[float] = field(default_factory=list)
    repeated_queries: int = 0  # LLM-only steps whose exact query had been answered already
    relations: list[str] = field(default_factory=list)  # the symbolic label behind each step
    wall_ms: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _true_state(observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
    """The state the record keeps: the true one when a sensor wrapper changed what the policy observes."""
    return np.asarray(info.get(TRUE_STATE_KEY, observation), dtype=np.float64)


def run_episode(env: gym.Env, policy: Policy, seed: int, options: dict[str, Any] | None = None) -> EpisodeRecord:
    """Reset with (seed, options), then act until the goal holds or the horizon T truncates (Algorithm 1).

    The policy sees the observation; the record keeps the true state (``info["true_state"]`` behind a sensor
    wrapper), and the policy's reset info leaves that key out.
    """
    started = time.perf_counter()
    observation, info = env.reset(seed=seed, options=options)
    unwrapped = env.unwrapped
    horizon = env.spec.max_episode_steps if env.spec and env.spec.max_episode_steps else 0
    state = _true_state(observation, info)
    record = EpisodeRecord(
        method=policy.name, model=getattr(policy, "model_spec", "-"), relation=info["relation"],
        instruction=info["instruction"], seed=seed, preset=unwrapped.preset, delta_max=unwrapped.delta_max,
        horizon=horizon, start_state=state.tolist(), feasible=info["feasible"],
        initially_satisfied=info["initially_satisfied"], optimal_steps=info["optimal_steps"],
    )
    record.distances.append(info["distance"])
    record.normalized_distances.append(info["normalized_distance"])
    record.trajectory.append(state[:2].tolist())
    policy.reset({key: value for key, value in info.items() if key != TRUE_STATE_KEY})
    success, steps = info["success"], 0
    while not success:  # the goal test comes first: a start that already satisfies it takes 0 steps
        action = policy.act(observation)
        observation, _, terminated, truncated, info = env.step(action)
        steps += 1
        record.actions.append((np.asarray(action, dtype=float) * info["action_scale"]).tolist())
        record.distances.append(info["distance"])
        record.normalized_distances.append(info["normalized_distance"])
        record.trajectory.append(_true_state(observation, info)[:2].tolist())
        success = bool(terminated)
        if truncated:
            break
    record.success, record.steps = bool(success), steps
    stats = policy.stats
    record.llm_calls, record.invalid_llm_outputs = stats.llm_calls, stats.invalid_llm_outputs
    record.decision_ms, record.relations = list(stats.decision_ms), list(stats.relations)
    record.repeated_queries = stats.repeated_queries
    record.wall_ms = (time.perf_counter() - started) * 1000.0
    return record
