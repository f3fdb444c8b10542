"""LLM-only, the paper's baseline: the language model predicts absolute target coordinates at every step."""

from __future__ import annotations

import time

import numpy as np

from nesyctl.errors import BackendTimeoutError, ConfigError
from nesyctl.policies.base import Policy
from nesyctl.policies.llm_dl import check_invalid_handling
from nesyctl.relations import WORKSPACE_SIZE


class LLMOnlyPolicy(Policy):
    """Displacement = predicted (x, y) - current red position, bounded only by the workspace (paper Sec. 4.1.3).

    Needs `make_env(bounded=False)`. An invalid prediction (after the reasoner's one retry) holds still. A step
    whose query repeats an earlier one exactly (same instruction, same serialized state) reuses the model's greedy
    answer; it counts in `stats.repeated_queries`, not in `llm_calls` or `decision_ms`.

    `retries` and `on_invalid="keep_last"` (move towards the last valid target) are those of `LLMDLPolicy`.
    """

    name = "llm"
    bounded = False

    def __init__(self, reasoner, model_spec: str, on_invalid: str = "hold", retries: int = 0) -> None:
        super().__init__()
        check_invalid_handling(on_invalid, retries)
        self.reasoner, self.model_spec = reasoner, model_spec
        self.on_invalid, self.retries = on_invalid, retries
        self.action_scale = 1.0
        self._last_target: tuple[float, float] | None = None

    def reset(self, info) -> None:
        super().reset(info)
        self.action_scale = float(info["action_scale"])
        if self.action_scale < WORKSPACE_SIZE:
            raise ConfigError(f"LLM-only moves to the coordinates the model writes, but this env bounds each move to "
                              f"{self.action_scale:g} px; make it with nesyctl.env.make_env(bounded=False) or "
                              "gymnasium.make('nesyctl/PlanarRelation-v0', bounded=False)")
        self._last_target = None

    def act(self, observation: np.ndarray) -> np.ndarray:
        self.require_reset()
        target = self._target(observation)
        self.stats.relations.append("coordinates")
        if target is None:
            return np.zeros(2)
        displacement = np.asarray(target, dtype=float) - observation[:2]
        return np.clip(displacement / self.action_scale, -1.0, 1.0)

    def _target(self, observation: np.ndarray) -> tuple[float, float] | None:
        for _ in range(1 + self.retries):
            started = time.perf_counter()
            try:
                decision = self.reasoner.predict(self.instruction, observation)
            except BackendTimeoutError:
                self.stats.count_decision(1, False, (time.perf_counter() - started) * 1000.0)
                continue
            if decision.attempts == 0:  # an exact repeat of an earlier query, answered from the reasoner's memory
                self.stats.repeated_queries += 1
            else:
                self.stats.count_decision(decision.attempts, decision.valid, decision.latency_ms)
            if decision.valid and decision.target is not None:
                self._last_target = decision.target
                return decision.target
        return self._last_target if self.on_invalid == "keep_last" else None
