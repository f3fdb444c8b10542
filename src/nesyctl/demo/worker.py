"""The threads that run the demo's episodes, and the bound on the episodes admitted at once.

llama.cpp must never run two calls at once on one model, so every job that may call a model runs on that
model's **lane**: one thread per model, taking jobs in arrival order (loading the model, reading the goal,
every step of an LLM method). A job that calls no model (every step of DL-only, and of LLM+DL in the scene
world, which executes the program read at the start) runs on the **control lane**, a thread of its own, so
it never waits behind model work, however long that takes (a first scene episode with a model that needs the
few-shot bank builds it first). Every job that touches an arm env (MuJoCo: its EGL context belongs to one
thread) runs on the **arm lane**, a thread of its own too, so arm episodes take turns with each other only.
Each episode has at most one job waiting at a time, so the episodes on a
lane take turns step by step. At most ``capacity`` episodes are admitted in all; the next request is refused
at once with "busy, try again" instead of waiting without bound.

``admit``, ``release`` and ``call`` belong to the server's event loop (one thread), so the counters need no
lock; lanes are created under one.
"""

from __future__ import annotations

import asyncio
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, TypeVar

T = TypeVar("T")
OUTCOMES = ("finished", "failed", "cancelled")
CONTROL_LANE = "control"  # jobs that call no model
ARM_LANE = "arm"  # jobs that create, reset, step, render or close an arm env (nesyctl.demo.arm_episode)


def model_lane(model: str) -> str:
    """The lane of every job that may call ``model``."""
    return f"model {model}"


class Busy(Exception):
    """Every episode slot is taken."""


@dataclass
class Ticket:
    """An admitted episode's slot; :meth:`release` gives it back once, with how the episode ended."""

    worker: EpisodeWorker
    outcome: str = "cancelled"  # what a stream that stops without saying otherwise was: the page went away
    steps: int = 0
    released: bool = field(default=False, init=False)

    def release(self) -> None:
        if not self.released:
            self.released = True
            self.worker.finish(self)


class EpisodeWorker:
    """One single-thread executor per lane, an admission bound, and counters for ``GET /api/health``."""

    def __init__(self, capacity: int) -> None:
        if capacity < 1:
            raise ValueError(f"capacity must be at least 1 episode, got {capacity}")
        self.capacity = capacity
        self.active = 0
        self.counts = {"admitted": 0, "refused": 0, "steps": 0, **{outcome: 0 for outcome in OUTCOMES}}
        self._lanes: dict[str, ThreadPoolExecutor] = {}
        self._lock = threading.Lock()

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

    def lane(self, name: str) -> ThreadPoolExecutor:
        with self._lock:
            if name not in self._lanes:
                self._lanes[name] = ThreadPoolExecutor(max_workers=1, thread_name_prefix=f"nesyctl {name}")
            return self._lanes[name]

    async def call(self, lane: str, function: Callable[..., T], *args: Any) -> T:
        """Run ``function(*args)`` on ``lane`` after the jobs already waiting there; cancelling the caller
        drops the job if it has not started (a job that has started runs to its end)."""
        return await asyncio.get_running_loop().run_in_executor(self.lane(lane), function, *args)

    def call_now(self, lane: str, function: Callable[..., T], *args: Any) -> T:
        """The same from ordinary code (start-up): wait for the result here."""
        return self.lane(lane).submit(function, *args).result()

    def call_later(self, lane: str, function: Callable[..., Any], *args: Any) -> None:
        """Queue a job whose result nobody waits for (closing an episode's env after its last step)."""
        self.lane(lane).submit(function, *args)

    def snapshot(self) -> dict[str, int]:
        return {"active_episodes": self.active, "max_episodes": self.capacity, **self.counts}

    def shutdown(self) -> None:
        with self._lock:
            lanes, self._lanes = list(self._lanes.values()), {}
        for executor in lanes:
            executor.shutdown(wait=False, cancel_futures=True)
