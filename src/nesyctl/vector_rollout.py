"""DL-only episodes played N at a time on the vector env, with one batched controller forward per step.

The batched twin of `rollout.run_episode` for the DL-only method: the same `EpisodeRecord` rows, so the
results store, metrics and reports take them unchanged.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from nesyctl import relations as rel
from nesyctl.controller.model import DeltaController, encode
from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON
from nesyctl.errors import ConfigError
from nesyctl.policies.dl import DLPolicy
from nesyctl.rollout import EpisodeRecord
from nesyctl.vector_env import PlanarRelationVectorEnv, make_vector_env

DEFAULT_NUM_ENVS = 256


@dataclass
class _Slot:
    """The episode one env of the vector env is playing."""

    index: int  # position in the caller's list of seeds
    record: EpisodeRecord
    relation_index: int
    started: float


def run_dl_episodes(controller: DeltaController, seeds: Sequence[int],
                    options: dict[str, Any] | Sequence[dict[str, Any] | None] | None = None, *,
                    preset: str = "benchmark", delta_max: float = DEFAULT_DELTA_MAX, horizon: int = DEFAULT_HORIZON,
                    num_envs: int = DEFAULT_NUM_ENVS, exact: bool = False) -> list[EpisodeRecord]:
    """The records that `run_episode(make_env(preset, delta_max, horizon), DLPolicy(controller), seed, options)`
    gives, one per seed and in the same order; `options` is one dict for every episode or one per seed.

    Up to `num_envs` episodes run at once; an env whose episode ends starts the next pending one (its seed and
    options through `reset_mask`). The batched forward sums in another order than the one-row forward of
    `DLPolicy` (BLAS), so displacements differ from the sequential ones by float32 rounding (about 1e-4 px);
    `exact=True` runs the controller one row at a time instead and gives the sequential rows bit for bit.
    `wall_ms` is each episode's time in flight, shared with the episodes beside it.
    """
    seeds = list(seeds)
    per_episode = list(options) if isinstance(options, (list, tuple)) else [options] * len(seeds)
    if len(per_episode) != len(seeds):
        raise ConfigError(f"options must be one dict or one per seed ({len(seeds)}), got {len(per_episode)}")
    if not seeds:
        return []
    env = make_vector_env(min(num_envs, len(seeds)), preset=preset, delta_max=delta_max, horizon=horizon)
    try:
        return _BatchedRollout(env, controller, seeds, per_episode, exact).run()
    finally:
        env.close()


class _BatchedRollout:
    """The queue of episodes, the episode each env is playing, and the records of those that ended."""

    def __init__(self, env: PlanarRelationVectorEnv, controller: DeltaController, seeds: list[int],
                 per_episode: list[dict[str, Any] | None], exact: bool) -> None:
        self.env, self.controller, self.seeds, self.per_episode, self.exact = env, controller, seeds, per_episode, exact
        self.pending = iter(range(len(seeds)))
        self.slots: list[_Slot | None] = [None] * env.num_envs
        self.records: list[EpisodeRecord | None] = [None] * len(seeds)
        self.observations = np.zeros((env.num_envs, 4))

    def run(self) -> list[EpisodeRecord]:
        env, free = self.env, np.ones(self.env.num_envs, dtype=bool)
        while True:
            self._start_episodes(free)
            active = np.array([slot is not None for slot in self.slots])
            if not active.any():
                return self.records  # type: ignore[return-value]  # every episode has ended
            actions = np.zeros((env.num_envs, 2))
            actions[active] = self._moves(active) / env.action_scale
            self.observations, _, terminated, truncated, info = env.step(actions)
            free = self._record_step(active, actions * env.action_scale, info, terminated | truncated, terminated)

    def _start_episodes(self, free: np.ndarray) -> None:
        """Reset every free env with the next pending episode; an episode whose start already satisfies the goal
        ends at once (0 steps, as in `run_episode`) and frees its env again."""
        env = self.env
        while free.any():
            assigned: dict[int, int] = {}
            for slot in np.flatnonzero(free):
                index = next(self.pending, None)
                if index is None:
                    break
                assigned[int(slot)] = index
            if not assigned:
                return
            mask = np.zeros(env.num_envs, dtype=bool)
            mask[list(assigned)] = True
            slot_seeds: list[int | None] = [None] * env.num_envs
            slot_options: list[dict[str, Any]] = [{} for _ in range(env.num_envs)]
            for slot, index in assigned.items():
                slot_seeds[slot], slot_options[slot] = self.seeds[index], dict(self.per_episode[index] or {})
            keys = sorted({key for option in slot_options for key in option})
            started = time.perf_counter()
            self.observations, info = env.reset(seed=slot_seeds, options={
                "reset_mask": mask, **{key: [option.get(key) for option in slot_options] for key in keys}})
            free[:] = False
            for slot, index in assigned.items():
                record = self._new_record(self.seeds[index], slot, info)
                self.slots[slot] = _Slot(index, record, rel.relation_index(record.relation), started)
                if info["success"][slot]:
                    record.success = True
                    self._finish(slot)
                    free[slot] = True

    def _new_record(self, seed: int, slot: int, info: dict[str, Any]) -> EpisodeRecord:
        env, observation, optimal = self.env, self.observations[slot], info["optimal_steps"][slot]
        record = EpisodeRecord(
            method=DLPolicy.name, model=DLPolicy.model_spec, relation=str(info["relation"][slot]),
            instruction=str(info["instruction"][slot]), seed=seed, preset=env.preset, delta_max=env.delta_max,
            horizon=env.max_episode_steps, start_state=observation.tolist(), feasible=bool(info["feasible"][slot]),
            initially_satisfied=bool(info["initially_satisfied"][slot]),
            optimal_steps=None if optimal is None else int(optimal),
        )
        record.distances.append(float(info["distance"][slot]))
        record.normalized_distances.append(float(info["normalized_distance"][slot]))
        record.trajectory.append(observation[:2].tolist())
        return record

    @torch.no_grad()
    def _moves(self, active: np.ndarray) -> np.ndarray:
        """The controller's displacements in px for the active envs: (B, 4) -> (B, 2)."""
        states = self.observations[active]
        relation_index = np.array([self.slots[slot].relation_index for slot in np.flatnonzero(active)])
        if self.exact:
            return np.stack([self.controller.predict(state, rel.RELATIONS[index])
                             for state, index in zip(states, relation_index, strict=True)])
        inputs = torch.from_numpy(encode(states, relation_index, self.controller.config))
        return self.controller(inputs).double().numpy()

    def _record_step(self, active: np.ndarray, moves: np.ndarray, info: dict[str, Any], ended: np.ndarray,
                     terminated: np.ndarray) -> np.ndarray:
        """Append one step to every active episode; returns the envs whose episodes ended."""
        moves_px, red = moves.tolist(), self.observations[:, :2].tolist()
        distances, normalized = info["distance"].tolist(), info["normalized_distance"].tolist()
        for slot in np.flatnonzero(active):
            record = self.slots[slot].record
            record.steps += 1
            record.actions.append(moves_px[slot])
            record.distances.append(distances[slot])
            record.normalized_distances.append(normalized[slot])
            record.trajectory.append(red[slot])
            record.relations.append(record.relation)
            if ended[slot]:
                record.success = bool(terminated[slot])
                self._finish(slot)
        return ended & active

    def _finish(self, slot: int) -> None:
        done = self.slots[slot]
        done.record.wall_ms = (time.perf_counter() - done.started) * 1000.0
        self.records[done.index], self.slots[slot] = done.record, None
