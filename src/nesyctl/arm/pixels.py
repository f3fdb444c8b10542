"""``--obs pixels`` for the arm: the policy sees object positions read from the top camera, not the state.

``ArmPixelsObservation(env)`` renders the top camera (RGB and MuJoCo's depth image) after every reset and
step, locates the objects (:class:`nesyctl.arm.perception.TablePerception`) and puts those positions in the
observation; the env still judges success on the true state, which ``info["true_state"]`` carries (as the
other worlds' sensor wrappers do). The gripper's own state is proprioception and stays exact.

What the camera cannot see well is estimated, the way a robot keeps track of what it holds: the view of
anything within ``OCCLUSION_RADIUS_M`` of the grip site (horizontally) is not trusted (the hand hides part of
it, and what shows between the fingers lies lower than its top); an object the fingers hold (its last
estimate in the hand, the fingers closed to an object's width, and the last command not opening them) moves
with the grip site; any other object not seen keeps its last estimate. At reset the arm is clear of the view,
so every object is seen.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.expert import HELD_OPENING_M, RELEASE
from nesyctl.arm.perception import TablePerception
from nesyctl.wrappers.base import copy_observation, with_true_state

CAMERA_PX = 240  # the frame perception reads (measured: 1.5 mm median error, no object confused in 120)
OCCLUSION_RADIUS_M = 0.045  # the open fingers reach 3.5 cm from the grip site, an object's edge 1.25 cm more


class ArmPixelsObservation(gym.Wrapper):
    """Replaces ``positions`` with what the top camera shows (module docstring)."""

    def __init__(self, env: gym.Env, size: int = CAMERA_PX) -> None:
        super().__init__(env)
        self.size = size
        self.perception: TablePerception | None = None
        self._estimate = np.zeros((0, 3))
        self._hand: np.ndarray | None = None
        self._grip = 0.0  # the last gripper command (positive: opening; the policy's own, so known exactly)
        self.unseen_steps = 0  # steps on which some object was estimated rather than seen

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observation, info = self.env.reset(seed=seed, options=options)
        self.perception = TablePerception(info["objects"], self.size)
        self._estimate = np.full((len(info["objects"]), 3), np.nan)
        self._hand, self._grip, self.unseen_steps = None, 0.0, 0
        return self._observe(observation), with_true_state(info, observation)

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        self._grip = float(np.asarray(action, dtype=np.float64).reshape(-1)[3])
        return self._observe(observation), reward, terminated, truncated, with_true_state(info, observation)

    def _observe(self, observation: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        sim = self.env.unwrapped.sim
        previous = self._estimate if np.all(np.isfinite(self._estimate)) else None
        seen = self.perception.locate(sim.render(self.size, self.size), sim.render(self.size, self.size, depth=True),
                                      previous)
        gripper = np.asarray(observation["gripper"], dtype=np.float64)
        hand = gripper[:3]
        held = np.zeros(len(seen), dtype=bool)
        if self._hand is not None and gripper[3] < HELD_OPENING_M and self._grip < RELEASE / 2:
            near = np.linalg.norm(self._estimate - self._hand, axis=1) < c.HAND_RADIUS_M
            held = near & np.isfinite(self._estimate[:, 0])
            self._estimate[held] += hand - self._hand  # carried along with the hand
        under_hand = np.linalg.norm(seen[:, :2] - hand[:2], axis=1) < OCCLUSION_RADIUS_M
        visible = np.isfinite(seen[:, 0]) & ~held & ~under_hand
        self._estimate[visible] = seen[visible]
        missing = ~np.isfinite(self._estimate[:, 0])
        self._estimate[missing] = np.asarray(observation["positions"])[: len(seen)][missing]  # never seen: truth
        self.unseen_steps += int(np.any(~visible))
        self._hand = hand.copy()
        result = copy_observation(observation)
        result["positions"][: len(seen)] = self._estimate
        return result
