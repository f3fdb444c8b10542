"""Play a sweep into its folder, resuming where a previous run stopped (``nesyctl reproduce``).

The runner walks the (method, model) groups of the grid; :func:`nesyctl.experiments.playing.play_group`
plays each (one policy per group, so each model loads once, optionally ``lockstep`` episodes at a time) and
this process appends each row the moment it arrives - from this process or from Ray actors. A model that
cannot be loaded, or a server that stops answering, fails only its own cells: the error goes to
``errors.jsonl`` and the grid goes on with the next cell.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from nesyctl.errors import ConfigError
from nesyctl.experiments import provenance
from nesyctl.experiments.grid import NO_MODEL, EpisodeSpec, SweepConfig, episodes
from nesyctl.experiments.playing import (
    CellsFailed,
    Event,
    ModelLoaded,
    describe_model,
    error_text,
    play_group,
)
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
DEFAULT_LOCKSTEP = 32  # episodes whose decisions share one batch (llama.cpp holds 31 batch sequences)
EXECUTORS = ("local", "ray")


def run_sweep(config: SweepConfig, directory: Path, *, command_line: Sequence[str] | None = None,
              progress_stream: Any = None, lockstep: int = DEFAULT_LOCKSTEP, executor: str = "local",
              address: str | None = None) -> SweepOutcome:
    """Run every episode of ``config`` not yet in ``directory`` and return what happened.

    ``lockstep`` episodes of an LLM method at a time share their model calls (1: one episode at a time).
    ``executor="ray"`` plays the cells as Ray tasks (:mod:`nesyctl.experiments.ray_executor`; ``address`` of
    a running cluster, default a local one); either way this process alone writes ``directory``.
    """
    if lockstep < 1:
        raise ConfigError(f"--lockstep must be at least 1 episode, got {lockstep}")
    if executor not in EXECUTORS:
        raise ConfigError(f"unknown executor {executor!r}; choose one of {', '.join(EXECUTORS)}")
    if executor == "ray":
        from nesyctl.experiments.ray_executor import connect

        connect(address)  # an unreachable cluster or a missing ray fails before anything is written
    manifest = provenance.build_manifest(config.as_dict(), command_line)
    store = open_store(Path(directory), config, manifest)
    with session(store, episodes(config), progress_stream, lockstep=lockstep, executor=executor) as run:
        writer = _Writer(store, run.outcome, run.progress, run.log)
        if executor == "ray":
            from nesyctl.experiments.ray_executor import play_groups

            events = play_groups(config, _grouped(run.pending), lockstep)
        else:
            events = (event for (method, model), group in _grouped(run.pending).items()
                      for event in play_group(config, method, model, group, lockstep))
        for event in events:
            writer.write(event)
    return run.outcome


@dataclass
class Session:
    """One invocation over a results folder: the episodes still to play, and what is kept while they run."""

    pending: list[Any]
    outcome: SweepOutcome
    progress: Progress
    log: RunLog


@contextmanager
def session(store: ResultStore, plan: Sequence[Any], progress_stream: Any = None,
            **log_fields: Any) -> Iterator[Session]:
    """The episodes of ``plan`` not yet in ``store``, with the outcome, progress bar and run log of this
    invocation; on leaving, the log records the wall time and whether the run finished (it did not on an
    exception, a kill leaves the last periodic save)."""
    done = store.done_keys()
    pending = [spec for spec in plan if spec.key not in done]
    outcome = SweepOutcome(store.directory, skipped=len(plan) - len(pending))
    progress = Progress(len(plan), progress_stream, already_done=outcome.skipped)
    log = RunLog(store, pending=len(pending), skipped=outcome.skipped, **log_fields)
    finished = False
    try:
        yield Session(pending, outcome, progress, log)
        finished = True
    finally:
        progress.close()
        outcome.elapsed_s = time.monotonic() - log.started
        log.save(outcome, finished=finished)


@dataclass
class _Writer:
    """The one writer of a results folder: stores each event the moment it arrives."""

    store: ResultStore
    outcome: SweepOutcome
    progress: Progress
    log: RunLog

    def write(self, event: Event) -> None:
        if isinstance(event, ModelLoaded):
            _record_description(self.store, event.model, event.description)
        elif isinstance(event, CellsFailed):
            fail_cells(self.store, self.outcome, self.progress, list(event.specs), event.error, event.stage)
        else:
            spec = event.spec
            self.store.append(event.row)
            self.outcome.ran += 1
            self.progress.advance(f"{spec.method} {spec.model} {spec.relation} #{spec.index}")
            self.log.save(self.outcome)


class RunLog:
    """This invocation's entry in ``manifest["runs"]``: written at the start, every ``SAVE_INTERVAL_S`` and at
    the end, so the report can count the wall time of a run that was killed (up to its last save)."""

    def __init__(self, store: ResultStore, pending: int, skipped: int, lockstep: int = 1,
                 executor: str = "local") -> None:
        self.store, self.started, self._saved = store, time.monotonic(), time.monotonic()
        manifest = store.manifest()
        runs = manifest.setdefault("runs", [])
        self.index = len(runs)
        self.entry: dict[str, Any] = {"started": provenance.now_iso(), "pending": pending, "skipped": skipped,
                                      "ran": 0, "elapsed_s": 0.0, "failed_cells": 0, "lockstep": lockstep,
                                      "executor": executor}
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


def _grouped(pending: list[EpisodeSpec]) -> dict[tuple[str, str], list[EpisodeSpec]]:
    groups: dict[tuple[str, str], list[EpisodeSpec]] = {}
    for spec in pending:
        groups.setdefault((spec.method, spec.model), []).append(spec)
    return groups


def fail_cells(store: ResultStore, outcome: SweepOutcome, progress: Progress, specs: Sequence[Any],
               error: Exception | str, stage: str) -> None:
    """Record one error per failed (method, model, relation) cell and count its episodes as done (failed);
    ``specs`` are the cell's episodes (anything with ``method``, ``model`` and ``relation``)."""
    cells: dict[tuple[str, str, str], int] = {}
    for spec in specs:
        cell = (spec.method, spec.model, spec.relation)
        cells[cell] = cells.get(cell, 0) + 1
    for (method, model, relation), missing in cells.items():
        entry = {"method": method, "model": model, "relation": relation, "stage": stage,
                 "episodes_missing": missing,
                 "error": error if isinstance(error, str) else error_text(error),
                 "time": provenance.now_iso()}
        store.append_error(entry)
        outcome.failed_cells.append(entry)
        reason = error.split(": ", 1)[-1] if isinstance(error, str) else error
        progress.message(f"nesyctl: {method} with {model} on {relation} failed ({reason}); the grid goes on")
    progress.done += len(specs)


def record_model(store: ResultStore, model: str, policy: Any) -> None:
    """Describe ``model`` (as ``policy`` loaded it) in the manifest, once per model; DL-only has none."""
    if model != NO_MODEL:
        _record_description(store, model, describe_model(policy, model))


def _record_description(store: ResultStore, model: str, description: dict[str, Any]) -> None:
    manifest = store.manifest()
    if model not in manifest.setdefault("models", {}):
        manifest["models"][model] = description
        store.write_manifest(manifest)
