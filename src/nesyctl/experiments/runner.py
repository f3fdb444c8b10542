"""Play a sweep into its folder, resuming where a previous run stopped (``nesyctl reproduce``).

The runner walks the (method, model) groups of ``grid.policy_groups``: it builds one policy per group (so each
model loads once), plays the group's pending episodes and appends each row the moment it ends. A model that
cannot be loaded, or a server that stops answering, fails only its own cells: the error goes to
``errors.jsonl`` and the grid goes on with the next cell.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nesyctl.errors import CheckpointError, NesyctlError
from nesyctl.experiments import provenance
from nesyctl.experiments.grid import LLM_METHODS, NO_MODEL, EpisodeSpec, SweepConfig, episodes
from nesyctl.experiments.progress import Progress
from nesyctl.experiments.store import ResultStore, open_store


@dataclass
class SweepOutcome:
    """What one invocation did: episodes run now, skipped as already stored, cells that failed."""

    directory: Path
    ran: int = 0
    skipped: int = 0
    failed_cells: list[dict[str, Any]] = field(default_factory=list)
    elapsed_s: float = 0.0


SAVE_INTERVAL_S = 30.0  # how often a running sweep refreshes its entry in the manifest


def build_policy(method: str, model: str, config: SweepConfig) -> Any:
    """``make_policy`` for the sweep; imported lazily so that listing and reporting never load a model."""
    from nesyctl.policies import make_policy

    return make_policy(method, model=None if model == NO_MODEL else model, replan=config.replan,
                       delta_max=config.delta_max)


def make_sweep_env(config: SweepConfig, policy: Any) -> Any:
    """The environment for one policy: LLM-only (``policy.bounded`` False) may cross the whole workspace in
    one step, as in the paper's Sec. 4.1.3; the controller methods move at most delta_max."""
    from nesyctl.env import make_env

    return make_env(preset=config.preset, delta_max=config.delta_max, horizon=config.horizon,
                    bounded=getattr(policy, "bounded", True))


def describe_model(policy: Any, model: str) -> dict[str, Any]:
    """The backend's ``describe()`` (file checksum or server address) if the policy exposes its backend."""
    for path in (("backend",), ("reasoner", "backend"), ("symbolic", "backend")):
        target = policy
        for name in path:
            target = getattr(target, name, None)
        if target is not None and hasattr(target, "describe"):
            return dict(target.describe())
    return {"spec": model}


def run_sweep(config: SweepConfig, directory: Path, *, command_line: Sequence[str] | None = None,
              progress_stream: Any = None) -> SweepOutcome:
    """Run every episode of ``config`` not yet in ``directory`` and return what happened."""
    manifest = provenance.build_manifest(config.as_dict(), command_line)
    store = open_store(Path(directory), config, manifest)
    done = store.done_keys()
    plan = episodes(config)
    pending = [spec for spec in plan if spec.key not in done]
    outcome = SweepOutcome(Path(directory), skipped=len(plan) - len(pending))
    progress = Progress(len(plan), progress_stream, already_done=outcome.skipped)
    log = RunLog(store, pending=len(pending), skipped=outcome.skipped)
    sweep = _Sweep(config, store, outcome, progress, log)
    finished = False
    try:
        for (method, model), group in _grouped(pending).items():
            sweep.run_group(method, model, group)
        finished = True
    finally:
        progress.close()
        outcome.elapsed_s = time.monotonic() - sweep.log.started
        sweep.log.save(outcome, finished=finished)
    return outcome


@dataclass
class _Sweep:
    """The state one invocation threads through its groups."""

    config: SweepConfig
    store: ResultStore
    outcome: SweepOutcome
    progress: Progress
    log: RunLog

    def run_group(self, method: str, model: str, group: list[EpisodeSpec]) -> None:
        """Play one (method, model) group with one policy; a failing model only fails its own cells."""
        from nesyctl.rollout import run_episode

        try:
            policy = build_policy(method, model, self.config)
        except CheckpointError:
            raise  # the controller is shared by every DL method: nothing sensible runs without it
        except NesyctlError as error:
            if method not in LLM_METHODS:
                raise
            _fail_cells(self.store, self.outcome, self.progress, group, error, stage="load")
            return
        _record_model(self.store, model, policy)
        env = make_sweep_env(self.config, policy)
        failed_relations: set[str] = set()
        try:
            for spec in group:
                if spec.relation in failed_relations:
                    continue
                try:
                    record = run_episode(env, policy, seed=spec.seed,
                                         options={"relation": spec.relation, "instruction": spec.instruction})
                except NesyctlError as error:  # e.g. a server that stopped answering: give up this cell
                    failed_relations.add(spec.relation)
                    remaining = [s for s in group if s.relation == spec.relation and s.index >= spec.index]
                    _fail_cells(self.store, self.outcome, self.progress, remaining, error, stage="episode")
                    continue
                self.store.append(episode_row(record.as_dict(), spec))
                self.outcome.ran += 1
                self.progress.advance(f"{method} {model} {spec.relation} #{spec.index}")
                self.log.save(self.outcome)
        finally:
            env.close()


class RunLog:
    """This invocation's entry in ``manifest["runs"]``: written at the start, every ``SAVE_INTERVAL_S`` and at
    the end, so the report can count the wall time of a run that was killed (up to its last save)."""

    def __init__(self, store: ResultStore, pending: int, skipped: int) -> None:
        self.store, self.started, self._saved = store, time.monotonic(), time.monotonic()
        manifest = store.manifest()
        runs = manifest.setdefault("runs", [])
        self.index = len(runs)
        self.entry: dict[str, Any] = {"started": provenance.now_iso(), "pending": pending, "skipped": skipped,
                                      "ran": 0, "elapsed_s": 0.0, "failed_cells": 0}
        runs.append(self.entry)
        store.write_manifest(manifest)

    def save(self, outcome: SweepOutcome, finished: bool | None = None) -> None:
        """Update the entry; without ``finished`` only if the last save is older than SAVE_INTERVAL_S."""
        now = time.monotonic()
        if finished is None and now - self._saved < SAVE_INTERVAL_S:
            return
        self.entry.update(ran=outcome.ran, elapsed_s=round(now - self.started, 3),
                          failed_cells=len(outcome.failed_cells))
        if finished:
            self.entry["finished"] = provenance.now_iso()
        manifest = self.store.manifest()
        manifest["runs"][self.index] = self.entry
        self.store.write_manifest(manifest)
        self._saved = now


def episode_row(record: dict[str, Any], spec: EpisodeSpec) -> dict[str, Any]:
    """The stored row: the rollout's record plus the sweep key (model is ``-`` for methods without an LLM)."""
    row = dict(record)
    row.update(method=spec.method, model=spec.model, relation=spec.relation, phrasing=spec.phrasing,
               episode=spec.index, seed=spec.seed, instruction=spec.instruction)
    return row


def _grouped(pending: list[EpisodeSpec]) -> dict[tuple[str, str], list[EpisodeSpec]]:
    groups: dict[tuple[str, str], list[EpisodeSpec]] = {}
    for spec in pending:
        groups.setdefault((spec.method, spec.model), []).append(spec)
    return groups


def _fail_cells(store: ResultStore, outcome: SweepOutcome, progress: Progress, specs: list[EpisodeSpec],
                error: Exception, stage: str) -> None:
    """Record one error per failed (method, model, relation) cell and count its episodes as done (failed)."""
    cells: dict[tuple[str, str, str], int] = {}
    for spec in specs:
        cell = (spec.method, spec.model, spec.relation)
        cells[cell] = cells.get(cell, 0) + 1
    for (method, model, relation), missing in cells.items():
        entry = {"method": method, "model": model, "relation": relation, "stage": stage,
                 "episodes_missing": missing, "error": f"{type(error).__name__}: {error}",
                 "time": provenance.now_iso()}
        store.append_error(entry)
        outcome.failed_cells.append(entry)
        progress.message(f"nesyctl: {method} with {model} on {relation} failed ({error}); the grid goes on")
    progress.done += len(specs)


def _record_model(store: ResultStore, model: str, policy: Any) -> None:
    if model == NO_MODEL:
        return
    manifest = store.manifest()
    if model not in manifest.setdefault("models", {}):
        manifest["models"][model] = describe_model(policy, model)
        store.write_manifest(manifest)
