"""A sweep over task families: the three methods x models x families x N in a world of goal programs.

The scene suite (:mod:`nesyctl.experiments.scene_suite`) and the arm suite (:mod:`nesyctl.experiments.arm_suite`)
are this sweep in their world. Episode i of a family uses seed ``seed + i`` in every method and model, so all of
them face the same task and instruction; DL-only runs once. Rows go to the results store (one JSON line per
episode, resumed by key: :mod:`nesyctl.experiments.store`), with the family in the key's ``relation`` column,
through the runner's session and its cell bookkeeping (:mod:`nesyctl.experiments.runner`). A world says how to
make its policy and env and play an episode (:class:`FamilyWorld`); the rest is here.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from nesyctl.errors import CheckpointError, ConfigError, NesyctlError
from nesyctl.experiments import provenance
from nesyctl.experiments.grid import NO_MODEL, PHRASINGS, checked_model_options, config_json
from nesyctl.experiments.runner import Session, SweepOutcome, fail_cells, record_model, session
from nesyctl.experiments.store import ResultStore, open_store

METHODS = ("dl", "llm", "llm+dl")
LLM_METHODS = frozenset({"llm", "llm+dl"})
DEFAULT_MODELS = ("gemma3-270m-nesy",)
EPISODES = 20  # per (method, model, family) cell, as the paper's N
QUICK_EPISODES = 2


@dataclass(frozen=True)
class FamilySweepConfig:
    """Everything that decides the outcome of a family sweep; a world's subclass adds its settings, sets
    ``suite`` and names its families (:meth:`all_families`)."""

    models: tuple[str, ...] = DEFAULT_MODELS
    methods: tuple[str, ...] = METHODS
    families: tuple[str, ...] = ()  # (): all of the world's
    episodes: int = EPISODES
    phrasing: str = "canonical"
    seed: int = 0
    suite: str = ""
    model_options: dict[str, Any] = field(default_factory=dict, hash=False)  # every model's backend options

    def all_families(self) -> tuple[str, ...]:
        """The world's task families (the sweep's when ``families`` is empty)."""
        raise NotImplementedError

    def choices(self) -> tuple[tuple[str, str, Sequence[str]], ...]:
        """The world's further (name, value, allowed) settings, checked after the phrasing."""
        return ()

    def __post_init__(self) -> None:
        families = self.all_families()
        if not self.families:
            object.__setattr__(self, "families", families)
        for name, values, allowed in (("method", self.methods, METHODS), ("family", self.families, families)):
            unknown = [value for value in values if value not in allowed]
            if unknown or not values or len(set(values)) != len(values):
                raise ConfigError(f"bad {name} list {','.join(values) or '(empty)'}; choose from {', '.join(allowed)}")
        for name, value, allowed in (("phrasing", self.phrasing, PHRASINGS), *self.choices()):
            if value not in allowed:
                raise ConfigError(f"unknown {name} {value!r}; choose one of {', '.join(allowed)}")
        if self.episodes < 1:
            raise ConfigError(f"--episodes must be at least 1, got {self.episodes}")
        object.__setattr__(self, "model_options", checked_model_options(self.model_options, self.methods,
                                                                        LLM_METHODS))
        if not LLM_METHODS & set(self.methods):
            object.__setattr__(self, "models", ())
        elif not self.models:
            raise ConfigError("the LLM methods need at least one model: pass --models")

    def as_dict(self) -> dict[str, Any]:
        return config_json(self)  # without model_options when there are none: older folders still resume


@dataclass(frozen=True)
class FamilyEpisodeSpec:
    """One episode of a family sweep; ``key`` identifies it in the results store."""

    method: str
    model: str
    family: str
    phrasing: str
    index: int
    seed: int
    instruction: str

    @property
    def key(self) -> tuple[str, str, str, str, int]:
        return (self.method, self.model, self.family, self.phrasing, self.index)

    @property
    def relation(self) -> str:  # what the runner's cell bookkeeping reads
        return self.family


def family_episodes(config: FamilySweepConfig, probe: Any,
                    phrase: Callable[[Any, int], str]) -> list[FamilyEpisodeSpec]:
    """Every episode, grouped by (method, model), then family, then index; ``phrase(env.unwrapped, seed)``
    words each task once on ``probe`` (closed after), and every method and model gets that sentence."""
    texts: dict[tuple[str, int], str] = {}
    try:
        for family in config.families:
            for index in range(config.episodes):
                probe.reset(seed=config.seed + index, options={"family": family})
                texts[family, index] = phrase(probe.unwrapped, config.seed + index)
    finally:
        probe.close()
    groups = [(method, model) for method in config.methods
              for model in (config.models if method in LLM_METHODS else (NO_MODEL,))]
    return [FamilyEpisodeSpec(method, model, family, config.phrasing, index, config.seed + index,
                              texts[family, index])
            for method, model in groups for family in config.families for index in range(config.episodes)]


def family_row(record: dict[str, Any], spec: FamilyEpisodeSpec, suite: str, **columns: Any) -> dict[str, Any]:
    """The stored row: the episode record plus the store's key columns (the family in ``relation``)."""
    row = dict(record)
    row.update(suite=suite, method=spec.method, model=spec.model, relation=spec.family, family=spec.family,
               phrasing=spec.phrasing, episode=spec.index, seed=spec.seed, instruction=spec.instruction,
               **columns, trajectory=[])  # the paths of every object are in "positions"
    return row


class FamilyWorld(Protocol):
    """What a family sweep asks of its world."""

    suite: str

    def episodes(self, config: FamilySweepConfig) -> list[FamilyEpisodeSpec]: ...

    def policy(self, config: FamilySweepConfig, method: str, model: str | None) -> Any: ...

    def env(self, config: FamilySweepConfig, policy: Any) -> Any: ...

    def episode(self, env: Any, policy: Any, spec: FamilyEpisodeSpec) -> Any: ...  # a record with as_dict()

    def row(self, record: dict[str, Any], spec: FamilyEpisodeSpec, config: FamilySweepConfig) -> dict[str, Any]: ...


def run_family_sweep(world: FamilyWorld, config: FamilySweepConfig, directory: Path, *,
                     command_line: Sequence[str] | None = None, progress_stream: Any = None,
                     **manifest_fields: Any) -> SweepOutcome:
    """Run every episode of ``config`` not yet in ``directory``; resumable, one row per episode.
    ``manifest_fields`` go into a new folder's manifest after the suite's name."""
    manifest = provenance.build_manifest(config.as_dict(), command_line)
    manifest.update(suite=world.suite, **manifest_fields)
    store = open_store(Path(directory), config, manifest)
    with session(store, world.episodes(config), progress_stream) as run:
        groups: dict[tuple[str, str], list[FamilyEpisodeSpec]] = {}
        for spec in run.pending:
            groups.setdefault((spec.method, spec.model), []).append(spec)
        for (method, model), group in groups.items():
            _play_group(world, config, store, run, method, model, group)
    return run.outcome


def _play_group(world: FamilyWorld, config: FamilySweepConfig, store: ResultStore, run: Session, method: str,
                model: str, group: list[FamilyEpisodeSpec]) -> None:
    """One (method, model) group's episodes with one policy; an error fails the rest of its family's cell."""
    try:
        policy = world.policy(config, method, None if model == NO_MODEL else model)
    except CheckpointError:
        raise
    except NesyctlError as error:
        fail_cells(store, run.outcome, run.progress, group, error, stage="load")
        return
    record_model(store, model, policy)
    env = world.env(config, policy)
    failed: set[str] = set()
    try:
        for spec in group:
            if spec.family in failed:
                continue
            try:
                record = world.episode(env, policy, spec)
            except NesyctlError as error:
                failed.add(spec.family)
                rest = [s for s in group if s.family == spec.family and s.index >= spec.index]
                fail_cells(store, run.outcome, run.progress, rest, error, stage="episode")
                continue
            store.append(world.row(record.as_dict(), spec, config))
            run.outcome.ran += 1
            run.progress.advance(f"{method} {model} {spec.family} #{spec.index}")
            run.log.save(run.outcome)
    finally:
        env.close()
