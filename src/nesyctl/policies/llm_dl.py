"""LLM+DL, the paper's method: the language model's relation label conditions the delta controller (Algorithm 1)."""

from __future__ import annotations

import numpy as np

from nesyctl import relations as rel
from nesyctl.controller import DeltaController
from nesyctl.errors import ConfigError
from nesyctl.policies.dl import ControllerPolicy

REPLAN_MODES = ("every_step", "once", "on_stall")
STALL_PX = 1e-6  # no progress towards the decided relation's goal: ask the model again


class LLMDLPolicy(ControllerPolicy):
    """pi(s, T) = pi_neu(s, pi_sym(s, T)) (Eq. 8), with pi_sym a `RelationReasoner` over a language model.

    `replan`: "every_step" asks the model at every step (the paper's default); "once" asks at the first step of an
    episode; "on_stall" asks again only when the last step made no progress towards the decided relation's goal.
    An invalid answer (after the reasoner's one retry) or `none` makes that step hold still.
    """

    name = "llm+dl"

    def __init__(self, controller: DeltaController, reasoner, model_spec: str, replan: str = "every_step") -> None:
        super().__init__(controller)
        if replan not in REPLAN_MODES:
            raise ConfigError(f"unknown replan mode {replan!r}; choose one of {', '.join(REPLAN_MODES)}")
        self.reasoner, self.model_spec, self.replan = reasoner, model_spec, replan
        self._relation: str | None = None
        self._last_distance: float | None = None

    def reset(self, info) -> None:
        super().reset(info)
        self._relation, self._last_distance = None, None

    def act(self, observation: np.ndarray) -> np.ndarray:
        self.require_reset()
        if self._needs_decision(observation):
            self._relation = self.decide(observation)
        if self._relation in rel.RELATIONS:
            self._last_distance = rel.distance_to_goal(observation, self._relation)
        return self.move(observation, self._relation)

    def decide(self, observation: np.ndarray) -> str | None:
        decision = self.reasoner.decide(self.instruction, observation)
        self.stats.count_decision(decision.attempts, decision.valid, decision.latency_ms)
        return decision.relation if decision.valid else None

    def _needs_decision(self, observation: np.ndarray) -> bool:
        if self.replan == "every_step" or not self.stats.decision_ms:
            return True
        if self.replan == "once":
            return False
        if self._relation not in rel.RELATIONS or self._last_distance is None:
            return True
        return rel.distance_to_goal(observation, self._relation) >= self._last_distance - STALL_PX
