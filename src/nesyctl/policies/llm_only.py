"""LLM-only, the paper's baseline: the language model predicts absolute target coordinates at every step."""

from __future__ import annotations

import numpy as np

from nesyctl.errors import ConfigError
from nesyctl.policies.base import Policy
from nesyctl.relations import WORKSPACE_SIZE


class LLMOnlyPolicy(Policy):
    """Displacement = predicted (x, y) - current red position, bounded only by the workspace (paper Sec. 4.1.3).

    Needs `make_env(bounded=False)`. An invalid prediction (after the reasoner's one retry) holds still. A step
    whose query repeats an earlier one exactly (same instruction, same serialized state) reuses the model's greedy
    answer; it counts in `stats.repeated_queries`, not in `llm_calls` or `decision_ms`.
    """

    name = "llm"
    bounded = False

    def __init__(self, reasoner, model_spec: str) -> None:
        super().__init__()
        self.reasoner, self.model_spec = reasoner, model_spec
        self.action_scale = 1.0

    def reset(self, info) -> None:
        super().reset(info)
        self.action_scale = float(info["action_scale"])
        if self.action_scale < WORKSPACE_SIZE:
            raise ConfigError(f"LLM-only moves to the coordinates the model writes, but this env bounds each move to "
                              f"{self.action_scale:g} px; make it with nesyctl.env.make_env(bounded=False) or "
                              "gymnasium.make('nesyctl/PlanarRelation-v0', bounded=False)")

    def act(self, observation: np.ndarray) -> np.ndarray:
        self.require_reset()
        decision = self.reasoner.predict(self.instruction, observation)
        if decision.attempts == 0:  # an exact repeat of an earlier query, answered from the reasoner's memory
            self.stats.repeated_queries += 1
        else:
            self.stats.count_decision(decision.attempts, decision.valid, decision.latency_ms)
        self.stats.relations.append("coordinates")
        if not decision.valid or decision.target is None:
            return np.zeros(2)
        displacement = np.asarray(decision.target, dtype=float) - observation[:2]
        return np.clip(displacement / self.action_scale, -1.0, 1.0)
