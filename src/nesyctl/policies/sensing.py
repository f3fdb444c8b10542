"""The agent's side of a sensor: perception (image -> state) and a state estimator in front of any policy.

``SensingPolicy(policy, perception=MarkerPerception(), estimator=KalmanEstimator(...))`` is itself a policy:
at each step it turns the observation into a state reading (the camera image through perception, or the
noisy state as it is), folds the reading into the estimator, lets the wrapped policy act on the estimate,
and tells the estimator the move the policy commanded (``action * action_scale`` px, the filter's known
input). Both the symbolic layer and the controller of the wrapped policy therefore see only what the
sensor delivered, never the true state. From the second step on, it also tells the estimator that the goal
of the relation the wrapped policy acted on does not hold yet (the episode was not terminated), which is
what keeps a filtered closed loop from stalling just short of the goal (``nesyctl.estimation``).

Fallback when the camera cannot see a marker: with an estimator, the hidden marker's rows are left out of
the update (blue keeps its estimate, red follows its commanded moves); without one, perception falls back
to where the marker was last seen in this episode. If a marker has not been seen at all yet, the step holds
still (zero action) and counts in ``perception_failures``; the next frame is tried again.

``readings`` and ``estimates`` keep, per step, the state before and after the estimator, so that a caller
who knows the truth (the runner, from ``info["true_state"]``) can measure both errors.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from nesyctl.policies.base import Policy
from nesyctl.relations import RELATIONS


class SensingPolicy(Policy):
    """Perception and/or estimation, then ``policy``; forwards everything else to ``policy``."""

    def __init__(self, policy: Policy, perception: Any = None, estimator: Any = None) -> None:
        super().__init__()
        self.policy, self.perception, self.estimator = policy, perception, estimator
        self.name, self.bounded, self.model_spec = policy.name, policy.bounded, policy.model_spec
        self.stats = policy.stats
        self.action_scale = 1.0
        self.readings: list[np.ndarray] = []
        self.estimates: list[np.ndarray] = []
        self.perception_failures = 0

    def __getattr__(self, name: str) -> Any:  # reasoner, controller, ...: those of the wrapped policy
        if name == "policy":
            raise AttributeError(name)
        return getattr(self.policy, name)

    def reset(self, info: Mapping[str, Any]) -> None:
        self.policy.reset(info)
        self.stats = self.policy.stats
        self.instruction, self.oracle_relation = self.policy.instruction, self.policy.oracle_relation
        self.action_scale = float(info.get("action_scale", 1.0))
        for part in (self.perception, self.estimator):
            if part is not None:
                part.reset()
        self.readings, self.estimates, self.perception_failures = [], [], 0

    def act(self, observation: np.ndarray) -> np.ndarray:
        reading = self._reading(observation)
        if reading is None:
            self.perception_failures += 1
            self.stats.relations.append("none")
            return np.zeros(2)
        estimate = reading
        if self.estimator is not None:
            estimate = self.estimator.update(reading)
            if self.stats.relations and self.stats.relations[-1] in RELATIONS:  # acted on it, and still running
                estimate = self.estimator.not_satisfied(self.stats.relations[-1])
        self.readings.append(np.array(reading, dtype=np.float64))
        self.estimates.append(np.array(estimate, dtype=np.float64))
        action = np.asarray(self.policy.act(estimate), dtype=np.float64)
        if self.estimator is not None:
            self.estimator.predict(action * self.action_scale)
        return action

    def _reading(self, observation: np.ndarray) -> np.ndarray | None:
        """The state this observation shows; None when the camera has not yet seen both markers."""
        if self.perception is None:
            return np.asarray(observation, dtype=np.float64)
        from nesyctl.perception import MarkerNotVisibleError

        if self.estimator is not None and self.estimator.x is not None:
            return self.perception.detect(observation).state  # nan rows: the estimator skips them
        try:
            return self.perception.locate(observation)
        except MarkerNotVisibleError:
            return None
