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

``readings`` and ``estimates`` keep, per step, the state before and after the estimator (nan where the
camera saw nothing), so that a caller who knows the truth (``estimation_errors`` with the episode's record)
can measure both errors.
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
            self.readings.append(np.full(4, np.nan))
            self.estimates.append(np.full(4, np.nan))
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


def estimation_errors(policy: SensingPolicy, start_state: list[float],
                      trajectory: list[list[float]]) -> dict[str, float]:
    """Mean marker position error (px, Euclidean, over both markers and every step) of the readings and of the
    estimates the policy acted on, against the true states of the episode's record (blue never moves)."""
    truth = [np.array([*red, *start_state[2:]]) for red in trajectory[: len(policy.estimates)]]

    def mean_error(states: list[np.ndarray]) -> float:
        errors = [np.hypot(s[0::2] - t[0::2], s[1::2] - t[1::2]) for s, t in zip(states, truth, strict=False)]
        values = np.concatenate(errors) if errors else np.array([])
        values = values[~np.isnan(values)]
        return float(values.mean()) if values.size else float("nan")

    return {"reading_error_px": mean_error(policy.readings), "estimate_error_px": mean_error(policy.estimates)}
