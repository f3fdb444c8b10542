"""Synthetic geometric training data for the delta controller (paper Eq. 20-23).

Worked example, ``right_of`` with m = 50, alpha = 1, delta_max = 100 and overshoot kappa = 2:
red at x_r = 300, blue at x_b = 420. The goal line is x_b + m = 470, so the paper's target is
dx* = alpha * max(0, 470 - 300) = 170 (Eq. 21). Two corrections make it learnable and exact:

1. the target is clipped to the action bound: dx* = min(170 + kappa, 100) = 100, because the tanh-bounded
   output can never exceed delta_max (the paper compares the un-squashed output with targets beyond it);
2. the target aims kappa px *past* the goal line, because landing exactly on x_b + m fails the >= test under
   floating-point error. From x_r = 400 the target is 472 - 400 = 72, so red lands at 472 >= 470 even with
   a px of controller error.

dy* = 0. States are uniform over S = W x W (Eq. 20), relations uniform over Omega; a share of the samples (the
trainer's default is half) is drawn in the final-step region instead, where a px of error costs a whole step. The
dataset has its own seeded generator, so the same seed gives the same dataset on any machine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nesyctl import relations as rel

OVERSHOOT_PX = 2.0  # kappa: aim this far past the goal line so that G's >= test holds after the final step


@dataclass(frozen=True)
class DeltaDataset:
    """States (N, 4), relation indices (N,), target displacements (N, 2) in px."""

    states: np.ndarray
    relation_index: np.ndarray
    targets: np.ndarray


def target_displacement(states: np.ndarray, relation_index: np.ndarray, alpha: float, delta_max: float,
                        margin: float = rel.MARGIN_PX, overshoot: float = OVERSHOOT_PX) -> np.ndarray:
    """Delta p* of Eq. 21-23 for each (state, relation), with the two corrections above: (N, 4), (N,) -> (N, 2)."""
    targets = np.zeros((len(states), 2))
    for index, relation in enumerate(rel.RELATIONS):
        rows = relation_index == index
        axis, sign = rel.axis_and_sign(relation)
        line = states[rows, 2 + axis] + sign * (margin + overshoot)
        gap = np.maximum(0.0, sign * (line - states[rows, axis]))  # distance still to go, past the line
        targets[rows, axis] = sign * np.minimum(alpha * gap, delta_max)
    return targets


def make_dataset(n: int, seed: int, alpha: float, delta_max: float, margin: float = rel.MARGIN_PX,
                 size: float = rel.WORKSPACE_SIZE, overshoot: float = OVERSHOOT_PX,
                 near_goal_fraction: float = 0.0) -> DeltaDataset:
    """N samples: s ~ Uniform(S), T ~ Uniform(Omega), target Delta p*(s, T).

    A `near_goal_fraction` of the samples instead puts red within 1.5 delta_max short of the goal line (the
    final-step region, where one px of error costs a step); the paper uses 0.
    """
    generator = np.random.default_rng(seed)
    states = generator.uniform(0.0, size, size=(n, 4))
    relation_index = generator.integers(len(rel.RELATIONS), size=n)
    near = generator.random(n) < near_goal_fraction
    shortfall = generator.uniform(-0.05 * delta_max, 1.5 * delta_max, size=n)
    for index, relation in enumerate(rel.RELATIONS):
        rows = near & (relation_index == index)
        axis, sign = rel.axis_and_sign(relation)
        line = states[rows, 2 + axis] + sign * margin
        states[rows, axis] = np.clip(line - sign * shortfall[rows], 0.0, size)
    targets = target_displacement(states, relation_index, alpha, delta_max, margin, overshoot)
    return DeltaDataset(states, relation_index, targets)
