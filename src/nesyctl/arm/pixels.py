"""``--obs pixels`` for the arm: the policy sees object positions read from the top camera, not the state.

``ArmPixelsObservation(env)`` renders the top camera (RGB and MuJoCo's depth image) after every reset and
step, locates the objects (:class:`nesyctl.arm.perception.TablePerception`) and puts those positions in the
observation; the env still judges success on the true state, which ``info["true_state"]`` carries (as the
other worlds' sensor wrappers do). The gripper's own state is proprioception and stays exact.

What the camera cannot see well is estimated, the way a robot keeps track of what it holds: the view of
anything within ``OCCLUSION_RADIUS_M`` of the grip site (horizontally) is not trusted (the hand hides part of
it, and what shows between the fingers lies lower than its top). An object counts as held once the closing
fingers stop on an object's width with its last estimate at the hand, and while they stay closed on it and
are not told to open; it then lies between the fingers, at the grip site horizontally (measured on the true
state: within 1 mm, 0.6 mm std), and rises and falls with the hand. Any other object not seen keeps its last
estimate. At reset the arm is clear of the view, so every object must be seen: one the camera cannot find
in the first frame (hidden by another, or off the view) is an error, never filled in from the true state.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from nesyctl.arm import constants as c
from nesyctl.arm.expert import EMPTY_OPENING_M, HELD_OPENING_M, RELEASE, STALLED_M_S
from nesyctl.arm.perception import TablePerception
from nesyctl.errors import ConfigError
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
        self._held: int | None = None  # the object the fingers hold
        self.unseen_steps = 0  # steps on which some object was estimated rather than seen

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observation, info = self.env.reset(seed=seed, options=options)
        self.perception = TablePerception(info["objects"], self.size)
        self._estimate = np.full((len(info["objects"]), 3), np.nan)
        self._hand, self._grip, self._held, self.unseen_steps = None, 0.0, None, 0
        seen = self._observe(observation)
        missing = [f'{o["color"]}_{o["shape"]}' for o, x in zip(info["objects"], self._estimate[:, 0], strict=True)
                   if np.isnan(x)]  # later frames keep the last estimate, so only the first can miss one
        if missing:
            raise ConfigError(f"the top camera cannot find {', '.join(missing)} at reset (hidden by another object "
                              "or outside its view); set objects apart on the table, or observe the true state")
        return seen, with_true_state(info, observation)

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
        self._held = self._holding(gripper)
        if self._held is not None:
            held[self._held] = True
            self._estimate[self._held, :2] = hand[:2]  # between the fingers
            self._estimate[self._held, 2] += hand[2] - self._hand[2]
        under_hand = np.linalg.norm(seen[:, :2] - hand[:2], axis=1) < OCCLUSION_RADIUS_M
        visible = np.isfinite(seen[:, 0]) & ~held & ~under_hand
        self._estimate[visible] = seen[visible]
        self.unseen_steps += int(np.any(~visible))
        self._hand = hand.copy()
        result = copy_observation(observation)
        result["positions"][: len(seen)] = self._estimate
        return result

    def _holding(self, gripper: np.ndarray) -> int | None:
        """The object the fingers hold now, if any: the one already held while the fingers stay closed on an
        object's width and are not told to open, or, once the closing fingers stop there, the one whose estimate
        lies at the hand."""
        opening, rate = float(gripper[3]), float(gripper[4])
        closed_on_something = EMPTY_OPENING_M < opening < HELD_OPENING_M and self._grip < RELEASE / 2
        if self._hand is None or not closed_on_something:
            return None
        if self._held is not None:
            return self._held
        if abs(rate) >= STALLED_M_S:  # still closing: nothing is held yet
            return None
        distance = np.linalg.norm(self._estimate - self._hand, axis=1)
        distance[~np.isfinite(distance)] = np.inf
        nearest = int(np.argmin(distance))
        return nearest if distance[nearest] < c.HAND_RADIUS_M else None
