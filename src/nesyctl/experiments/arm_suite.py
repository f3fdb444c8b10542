"""``nesyctl reproduce --suite arm``: the three methods x models x task families x N on the arm world.

The family sweep (:mod:`nesyctl.experiments.family_suite`) on the arm: episode i of a family uses seed
``seed + i`` in every method and model, so all of them face the same table and program; DL-only runs once.
Rows go to the same store as the scene suite's (kill -9 safe, resumed by key), with the family in the key's
``relation`` column. ``obs="pixels"`` runs every policy on positions read from the top camera.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nesyctl.experiments import family_suite
from nesyctl.experiments.family_suite import FamilyEpisodeSpec, FamilySweepConfig
from nesyctl.experiments.runner import SweepOutcome

SUITE = "arm"
OBSERVATIONS = ("state", "pixels")


@dataclass(frozen=True)
class ArmSweepConfig(FamilySweepConfig):
    """Everything that decides the outcome of an arm sweep."""

    obs: str = "state"
    suite: str = SUITE

    def all_families(self) -> tuple[str, ...]:
        from nesyctl.arm.families import FAMILIES

        return FAMILIES

    def choices(self) -> tuple[tuple[str, str, Sequence[str]], ...]:
        return (("observation", self.obs, OBSERVATIONS),)


def arm_episodes(config: ArmSweepConfig) -> list[FamilyEpisodeSpec]:
    """Every episode, grouped by (method, model), then family, then index; instructions shared by all."""
    from nesyctl.arm.env import make_arm_env
    from nesyctl.arm.language import instruction

    def phrase(world: Any, seed: int) -> str:
        return instruction(world.scene, world.program, seed=seed, style=config.phrasing)

    return family_suite.family_episodes(config, make_arm_env(), phrase)


class ArmWorld:
    """The arm world as a family sweep plays it (:class:`nesyctl.experiments.family_suite.FamilyWorld`)."""

    suite = SUITE

    def episodes(self, config: ArmSweepConfig) -> list[FamilyEpisodeSpec]:
        return arm_episodes(config)

    def policy(self, config: ArmSweepConfig, method: str, model: str | None) -> Any:
        from nesyctl.arm.policies import make_arm_policy

        return make_arm_policy(method, model=model, model_options=config.model_options)

    def env(self, config: ArmSweepConfig, policy: Any) -> Any:
        from nesyctl.arm.env import make_arm_env

        if config.obs != "pixels":
            return make_arm_env()
        from nesyctl.arm.pixels import ArmPixelsObservation

        return ArmPixelsObservation(make_arm_env())

    def episode(self, env: Any, policy: Any, spec: FamilyEpisodeSpec) -> Any:
        from nesyctl.arm.rollout import run_arm_episode

        return run_arm_episode(env, policy, seed=spec.seed,
                               options={"family": spec.family, "instruction": spec.instruction})

    def row(self, record: dict[str, Any], spec: FamilyEpisodeSpec, config: ArmSweepConfig) -> dict[str, Any]:
        """The arm record plus the store's key columns and the observation."""
        return family_suite.family_row(record, spec, SUITE, obs=config.obs)


def run_arm_sweep(config: ArmSweepConfig, directory: Path, *, command_line: Sequence[str] | None = None,
                  progress_stream: Any = None) -> SweepOutcome:
    """Run every arm episode of ``config`` not yet in ``directory``; resumable, one row per episode."""
    return family_suite.run_family_sweep(ArmWorld(), config, directory, command_line=command_line,
                                         progress_stream=progress_stream)
