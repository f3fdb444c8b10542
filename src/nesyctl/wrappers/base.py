"""What every sensor wrapper shares: a seeded random stream of its own, and the true state kept in ``info``.

A sensor wrapper changes only what the policy observes. The environment's reward, termination and ``info``
(``success``, ``distance``, ``normalized_distance``) are still computed by the environment from the true state;
the wrapper adds that true state as ``info["true_state"]`` (a copy of the unwrapped observation) so that a
rollout can record the real trajectory while the policy sees only the wrapped observation.

Randomness is reproducible: ``reset(seed=s)`` reseeds the wrapper's generator from ``(s, stream)``, so the same
episode seed gives the same noise in every run, and two wrappers with different ``stream`` numbers draw
independent noise from the same seed. A wrapper reset without any seed draws from the environment's own seed
(``np_random_seed``) without consuming the environment's generator, so the starts stay those of the bare env.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from nesyctl.errors import ConfigError

TRUE_STATE_KEY = "true_state"  # info key: the unwrapped observation (x_r, y_r, x_b, y_b) of this step


def with_true_state(info: dict[str, Any], observation: np.ndarray) -> dict[str, Any]:
    """``info`` plus the true state, unless an inner wrapper already put it there (it saw the truth first)."""
    if TRUE_STATE_KEY in info:
        return info
    return {**info, TRUE_STATE_KEY: np.array(observation, dtype=np.float64, copy=True)}


class SensorWrapper(gym.ObservationWrapper, gym.utils.RecordConstructorArgs):
    """Base class: subclasses implement ``observation`` (and may override ``start_episode``)."""

    stream: ClassVar[int] = 0  # distinguishes the random streams of different wrapper types

    def __init__(self, env: gym.Env, **constructor_args: Any) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, **constructor_args)
        gym.ObservationWrapper.__init__(self, env)
        self._rng: np.random.Generator | None = None

    @property
    def rng(self) -> np.random.Generator:
        if self._rng is None:
            self._seed_stream(None)
        assert self._rng is not None
        return self._rng

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        observation, info = self.env.reset(seed=seed, options=options)
        self._seed_stream(seed)
        self.start_episode()
        return self.observation(observation), with_true_state(info, observation)

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(action)
        return self.observation(observation), reward, terminated, truncated, with_true_state(info, observation)

    def start_episode(self) -> None:
        """Hook called after each reset, before the first observation is transformed."""

    def _seed_stream(self, seed: int | None) -> None:
        if seed is None:
            if self._rng is not None:
                return  # an unseeded reset continues the stream, as Gymnasium's np_random does
            env_seed = self.env.np_random_seed
            seed = env_seed if env_seed is not None and env_seed >= 0 else None
        self._rng = np.random.default_rng(None if seed is None else [int(seed), self.stream])


def require_state_space(env: gym.Env, wrapper: str) -> None:
    """State wrappers act on (x_r, y_r, x_b, y_b); a camera image is a different observation."""
    space = env.observation_space
    if not isinstance(space, gym.spaces.Box) or space.shape != (4,):
        raise ConfigError(f"{wrapper} perturbs the state (x_r, y_r, x_b, y_b), but this env observes "
                          f"{space}; apply it before PixelObservation, or use pixel_noise/blur for images")


def check_probability(name: str, value: float) -> float:
    if not 0.0 <= value < 1.0:
        raise ConfigError(f"{name} must be a probability in [0, 1), got {value}")
    return float(value)


def check_non_negative(name: str, value: float, unit: str) -> float:
    if not value >= 0.0:  # also refuses nan
        raise ConfigError(f"{name} must be >= 0 {unit}, got {value}")
    return float(value)
