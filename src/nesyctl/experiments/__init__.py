"""Experiments: the paper's sweep (grid), its durable results folder (store), the runner and the report.

``run_sweep(SweepConfig(...), out_dir)`` plays every pending episode into ``out_dir``;
``write_report(out_dir)`` turns the stored rows into the paper's tables and figures. The names load on
first use, so importing a submodule (the CLI does) does not pull in matplotlib.
"""

from __future__ import annotations

import importlib
from typing import Any

_HOMES = {"SweepConfig": "grid", "write_report": "report", "run_sweep": "runner"}
__all__ = sorted(_HOMES)


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
