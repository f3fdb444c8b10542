"""The one thread that runs every model call of every page, and the bound on the episodes waiting for it.

llama.cpp must never run two calls at once on one model, and a 2-core machine gains nothing from trying, so
every step of every episode (the model's decision, the controller, the env, the frame) is one job on a single
worker thread, taken in arrival order. Each episode has at most one job waiting at a time, so the episodes
take turns step by step. At most ``capacity`` episodes are admitted; the next request is refused at once with
"busy, try again" instead of waiting without bound.

``admit``, ``release`` and ``call`` belong to the server's event loop (one thread), so they need no lock.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, TypeVar

T = TypeVar("T")
OUTCOMES = ("finished", "failed", "cancelled")


class Busy(Exception):
    """Every episode slot is taken."""


@dataclass
class Ticket:
    """An admitted episode's slot; :meth:`release` gives it back once, with how the episode ended."""

    worker: ModelWorker
    outcome: str = "cancelled"  # what a stream that stops without saying otherwise was: the page went away
    steps: int = 0
    released: bool = field(default=False, init=False)

    def release(self) -> None:
        if not self.released:
            self.released = True
            self.worker.finish(self)


class ModelWorker:
    """A single-thread executor with an admission bound and counters for ``GET /api/health``."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1 episode, got {capacity}")
        self.capacity = capacity
        self.active = 0
        self.counts = {"admitted": 0, "refused": 0, "steps": 0, **{outcome: 0 for outcome in OUTCOMES}}
        self._executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="nesyctl-model")

    def admit(self) -> Ticket:
        """A slot for one more episode, or :class:`Busy` when all ``capacity`` slots are taken."""
        if self.active >= self.capacity:
            self.counts["refused"] += 1
            raise Busy(f"busy, try again in a few seconds: {self.active} episodes are running, the most this "
                       "demo serves at once")
        self.active += 1
        self.counts["admitted"] += 1
        return Ticket(self)

    def finish(self, ticket: Ticket) -> None:
        self.active -= 1
        self.counts[ticket.outcome if ticket.outcome in OUTCOMES else "failed"] += 1
        self.counts["steps"] += ticket.steps

    async def call(self, function: Callable[..., T], *args: Any) -> T:
        """Run ``function(*args)`` on the worker thread after the jobs already waiting; cancelling the caller
        drops the job if it has not started (a job that has started runs to its end)."""
        return await asyncio.get_running_loop().run_in_executor(self._executor, function, *args)

    def call_now(self, function: Callable[..., T], *args: Any) -> T:
        """The same from ordinary code (start-up): wait for the result here."""
        return self._executor.submit(function, *args).result()

    def call_later(self, function: Callable[..., Any], *args: Any) -> None:
        """Queue a job whose result nobody waits for (closing an episode's env after its last step)."""
        self._executor.submit(function, *args)

    def snapshot(self) -> dict[str, int]:
        return {"active_episodes": self.active, "max_episodes": self.capacity, **self.counts}

    def shutdown(self) -> None:
        self._executor.shutdown(wait=False, cancel_futures=True)
