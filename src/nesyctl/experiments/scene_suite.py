"""``nesyctl reproduce --suite scenes``: the three methods x models x task families x N on the scene world.

The family sweep (:mod:`nesyctl.experiments.family_suite`) on scenes, the paper's design
(:mod:`nesyctl.experiments.grid`): episode i of a family uses seed ``seed + i`` in every method and model, so
all of them face the same scene and program; methods without a language model (DL-only) run once. The
instruction of an episode is its program in plain words (``canonical``) or in varied generated words with
held-out vocabulary (``varied``), the same sentence for every method and model.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nesyctl.experiments import family_suite
from nesyctl.experiments.family_suite import FamilyEpisodeSpec, FamilySweepConfig
from nesyctl.experiments.runner import SweepOutcome

SUITE = "scenes"


@dataclass(frozen=True)
class SceneSweepConfig(FamilySweepConfig):
    """Everything that decides the outcome of a scene sweep."""

    delta_max: float = 100.0
    suite: str = SUITE

    def all_families(self) -> tuple[str, ...]:
        from nesyctl.scenes.families import FAMILIES

        return FAMILIES


def scene_episodes(config: SceneSweepConfig) -> list[FamilyEpisodeSpec]:
    """Every episode, grouped by (method, model), then family, then index; instructions shared by all."""
    from nesyctl.scenes.env import make_scene_env
    from nesyctl.scenes.language.generator import verbalize

    def phrase(world: Any, seed: int) -> str:
        return verbalize(world.scene, world.program, seed=seed, style=config.phrasing)[0]

    return family_suite.family_episodes(config, make_scene_env(delta_max=config.delta_max), phrase)


class SceneWorld:
    """The scene world as a family sweep plays it (:class:`nesyctl.experiments.family_suite.FamilyWorld`)."""

    suite = SUITE

    def episodes(self, config: SceneSweepConfig) -> list[FamilyEpisodeSpec]:
        return scene_episodes(config)

    def policy(self, config: SceneSweepConfig, method: str, model: str | None) -> Any:
        from nesyctl.scenes.policies import make_scene_policy

        return make_scene_policy(method, model=model, delta_max=config.delta_max, model_options=config.model_options)

    def env(self, config: SceneSweepConfig, policy: Any) -> Any:
        from nesyctl.scenes.env import make_scene_env

        return make_scene_env(delta_max=config.delta_max, bounded=policy.bounded)

    def episode(self, env: Any, policy: Any, spec: FamilyEpisodeSpec) -> Any:
        from nesyctl.scenes.rollout import run_scene_episode

        return run_scene_episode(env, policy, seed=spec.seed,
                                 options={"family": spec.family, "instruction": spec.instruction})

    def row(self, record: dict[str, Any], spec: FamilyEpisodeSpec, config: SceneSweepConfig) -> dict[str, Any]:
        """The scene record plus the store's key columns."""
        return family_suite.family_row(record, spec, SUITE)


def run_scene_sweep(config: SceneSweepConfig, directory: Path, *, command_line: Sequence[str] | None = None,
                    progress_stream: Any = None) -> SweepOutcome:
    """Run every scene episode of ``config`` not yet in ``directory``; resumable, one row per episode."""
    return family_suite.run_family_sweep(SceneWorld(), config, directory, command_line=command_line,
                                         progress_stream=progress_stream,
                                         executor="local")  # its cells always run in this process (no Ray)
