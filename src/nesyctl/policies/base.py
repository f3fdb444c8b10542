"""The policy interface that every method (DL-only, LLM-only, LLM+DL, baselines) implements.

A policy is dropped into any Gymnasium loop::

    obs, info = env.reset(seed=0)
    policy.reset(info)                 # reads info["instruction"] (and, for the oracle, info["relation"])
    while True:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        if terminated or truncated:
            break
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nesyctl.errors import ConfigError


@dataclass
class PolicyStats:
    """What a policy did in the current episode: language-model calls, invalid outputs, decision latencies."""

    llm_calls: int = 0
    invalid_llm_outputs: int = 0
    decision_ms: list[float] = field(default_factory=list)
    repeated_queries: int = 0  # steps answered from memory because the query repeated exactly (LLM-only)
    relations: list[str] = field(default_factory=list)  # the symbolic decision behind each step, if any

    def count_decision(self, attempts: int, valid: bool, latency_ms: float) -> None:
        """Book one reasoner decision: each attempt is a model call, each failed attempt an invalid output."""
        self.llm_calls += attempts
        self.invalid_llm_outputs += attempts - 1 + (0 if valid else 1)
        self.decision_ms.append(latency_ms)


class Policy(ABC):
    """Maps the 4-d observation (x_r, y_r, x_b, y_b) to a bounded delta action (dx, dy)."""

    name: str = "policy"
    bounded: bool = True  # False: moves are bounded only by the workspace (make_env(bounded=False))
    model_spec: str = "-"  # the language model behind the policy, "-" for none

    def __init__(self) -> None:
        self.stats = PolicyStats()
        self.instruction = ""
        self.oracle_relation: str | None = None
        self.started = False  # reset() has been called

    def reset(self, info: Mapping[str, Any]) -> None:
        """Start an episode: read the instruction (and the oracle relation) from the env's reset info."""
        self.stats = PolicyStats()
        self.instruction = str(info.get("instruction", ""))
        self.oracle_relation = info.get("relation")
        self.started = True

    def require_reset(self) -> None:
        if not self.started:
            raise ConfigError(f"call {type(self).__name__}.reset(info) with the env's reset info before act()")

    @abstractmethod
    def act(self, observation: np.ndarray) -> np.ndarray:
        """Return the action for this observation, shape (2,)."""
