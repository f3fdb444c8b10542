"""DL-only: the delta controller conditioned on the oracle relation; no language model (paper Sec. 4.1.3)."""

from __future__ import annotations

import numpy as np

from nesyctl.controller import DeltaController
from nesyctl.policies.base import Policy


class ControllerPolicy(Policy):
    """Shared by the controller-driven methods: turns a relation label into the controller's bounded move."""

    def __init__(self, controller: DeltaController) -> None:
        super().__init__()
        self.controller = controller
        self.action_scale = controller.config.delta_max

    def reset(self, info) -> None:
        super().reset(info)
        self.action_scale = float(info.get("action_scale", self.controller.config.delta_max))

    def move(self, observation: np.ndarray, relation: str | None) -> np.ndarray:
        """The env action for `relation`; holding still (zero) when there is no relation to act on."""
        self.require_reset()
        self.stats.relations.append(relation or "none")
        if relation is None or relation == "none":
            return np.zeros(2)
        return self.controller.predict(observation, relation) / self.action_scale


class DLPolicy(ControllerPolicy):
    """pi_neu(s, T*) with the ground-truth relation T* read from the env's info."""

    name = "dl"

    def act(self, observation: np.ndarray) -> np.ndarray:
        return self.move(observation, self.oracle_relation)
