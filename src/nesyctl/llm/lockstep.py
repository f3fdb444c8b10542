"""Lockstep decisions: episodes played in threads hand their model calls to one batch.

A sweep plays the episodes of a cell side by side, one thread each, every one with its own policy and
environment, exactly as the sequential loop plays them. Each policy's backend is a :class:`LockstepBackend`
view of one shared :class:`LockstepBatcher`: a call blocks until every episode still running has made its
call (or finished), and then all of them go to the real backend's :meth:`~nesyctl.llm.Backend.execute_batch`
together - a llama.cpp multi-sequence batch, or concurrent requests to a server.

    batcher = LockstepBatcher(backend)
    with batcher.members(len(specs)):           # every episode of the wave is a member
        ... thread i: with batcher.leaving(): run_episode(env, make_policy(..., backend_wrapper=lambda _:
                                                                             batcher.view(order=i)))

A batch lists its requests by the views' ``order`` (the episode index), so the same episodes make the same
batch however their threads were scheduled. An error reaches every caller whose request failed, as its own
exception.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from nesyctl.llm.base import Backend, Request, Response


@dataclass
class _Call:
    request: Request
    order: int
    outcome: Response | BaseException | None = None
    done: bool = False


@dataclass
class LockstepBatcher:
    """Collects one request from each member thread and runs them as one batch (see the module docstring)."""

    backend: Backend
    batches: int = 0  # batches run, for benchmarks
    requests: int = 0
    _members: int = 0
    _queue: list[_Call] = field(default_factory=list)
    _lock: threading.Condition = field(default_factory=threading.Condition)

    def view(self, order: int = 0) -> LockstepBackend:
        """A backend for one policy; ``order`` places its requests in a batch (lower first)."""
        return LockstepBackend(self, order)

    @contextlib.contextmanager
    def members(self, count: int) -> Iterator[None]:
        """Expect ``count`` member threads; each leaves with :meth:`leaving` when its episode ends."""
        with self._lock:
            self._members += count
        try:
            yield
        finally:
            with self._lock:
                self._members = 0

    @contextlib.contextmanager
    def leaving(self) -> Iterator[None]:
        """Wrap a member's whole episode: on exit (normal or not) it stops counting, so the rest go on."""
        try:
            yield
        finally:
            with self._lock:
                self._members -= 1
                batch = self._take_if_complete()
            self._run(batch)

    def execute(self, request: Request, order: int = 0) -> Response:
        call = _Call(request, order)
        with self._lock:
            self._queue.append(call)
            batch = self._take_if_complete()
        self._run(batch)
        with self._lock:
            while not call.done:
                self._lock.wait()
        if isinstance(call.outcome, BaseException):
            raise call.outcome
        assert isinstance(call.outcome, Response)
        return call.outcome

    def _take_if_complete(self) -> list[_Call]:
        """The queued calls, if every remaining member has one waiting (hold the lock)."""
        if not self._queue or len(self._queue) < self._members:
            return []
        batch, self._queue = sorted(self._queue, key=lambda call: call.order), []
        return batch

    def _run(self, batch: list[_Call]) -> None:
        if not batch:
            return
        try:
            outcomes: list[Any] = list(self.backend.execute_batch([call.request for call in batch]))
        except BaseException as error:  # noqa: BLE001 - every waiting caller must hear of it
            outcomes = [error] * len(batch)
        with self._lock:
            self.batches += 1
            self.requests += len(batch)
            for call, outcome in zip(batch, outcomes, strict=True):
                call.outcome, call.done = outcome, True
            self._lock.notify_all()


class LockstepBackend(Backend):
    """One policy's view of a :class:`LockstepBatcher`: the shared backend's identity, lockstep calls."""

    def __init__(self, batcher: LockstepBatcher, order: int = 0) -> None:
        inner = batcher.backend
        super().__init__(inner.spec, inner.model_name, inner.options)
        self.batcher, self.inner, self.order = batcher, inner, order
        self.specialization = inner.specialization
        self.supports_grammar = inner.supports_grammar  # type: ignore[misc]  # what the shared backend can do
        self.supports_scoring = inner.supports_scoring  # type: ignore[misc]

    def execute(self, request: Request) -> Response:
        return self.batcher.execute(request, self.order)

    def describe(self) -> dict[str, Any]:
        return self.inner.describe()
