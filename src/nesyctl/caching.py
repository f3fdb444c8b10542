"""A process-wide memo that computes each value once, even when several threads ask for it at the same time.

``functools.lru_cache`` lets concurrent first callers all compute the value (a sweep in lockstep starts 20
episode threads at once, each building the same example bank). ``computed_once`` holds a lock while it computes.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Callable
from typing import Any, TypeVar

Function = TypeVar("Function", bound=Callable[..., Any])


def computed_once(maxsize: int = 4) -> Callable[[Function], Function]:
    """``lru_cache(maxsize)`` whose misses are computed under a lock (one thread computes, the rest wait)."""

    def decorate(function: Function) -> Function:
        cached = functools.lru_cache(maxsize=maxsize)(function)
        lock = threading.RLock()  # re-entrant: a cached function may call another one

        @functools.wraps(function)
        def call(*args: Any, **kwargs: Any) -> Any:
            with lock:
                return cached(*args, **kwargs)

        call.cache_clear = cached.cache_clear  # type: ignore[attr-defined]
        return call  # type: ignore[return-value]

    return decorate
