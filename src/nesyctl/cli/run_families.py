"""What ``nesyctl run`` does alike in the worlds of task families (scene, arm): the episodes, the summary.

Episode i of a family uses seed + i, so every method and model meets the same task; its instruction is
``--instruction`` or the task phrased on a probe env with the episode's seed (DL-only reads no words, but the
record shows them). The summary's head and the way it is printed are the same in both worlds.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence
from typing import Any

from nesyctl.cli import checks, output, run_output


def play_families(args: argparse.Namespace, tasks: Sequence[str], probe: Any, phrase: Callable[[Any, int], str],
                  play: Callable[[str, int, str, bool], dict], summarize: Callable[[list[dict]], dict]
                  ) -> tuple[list[dict], dict[str, dict]]:
    """``--episodes`` records per family of ``tasks``, ``play(family, seed, instruction, first)`` each (``first``:
    the run's first episode); ``phrase(probe.unwrapped, seed)`` words a task. Returns the records and each
    family's ``summarize``; ``probe`` is closed after."""
    ticker = run_output.Ticker(len(tasks) * args.episodes)
    records: list[dict] = []
    families: dict[str, dict] = {}
    try:
        for family in tasks:
            rows: list[dict] = []
            for episode in range(args.episodes):
                seed = args.seed + episode
                instruction = args.instruction
                if instruction is None:
                    probe.reset(seed=seed, options={"family": family})
                    instruction = phrase(probe.unwrapped, seed)
                rows.append(play(family, seed, instruction, not records and not rows))
                ticker.advance()
            families[family] = summarize(rows)
            records += rows
    finally:
        probe.close()
    return records, families


def family_summary(args: argparse.Namespace, world: str, model: str, records: list[dict], totals: dict[str, Any],
                   *, obs: str | None = None, delta_max: float | None = None) -> dict[str, Any]:
    """The summary's head: the run's settings (``obs`` and ``delta_max`` where the world reads them), then
    ``totals`` (the records summarized) but for their episode count, which is ``episodes_total``."""
    summary = {"env": world, "method": args.method, "model": model,
               "model_options": checks.model_options(args.model_option), "task": args.task,
               "phrasing": args.phrasing if args.instruction is None else "given", "instruction": args.instruction,
               **({} if obs is None else {"obs": obs}),
               "episodes_per_task": args.episodes, "episodes_total": len(records),
               **({} if delta_max is None else {"delta_max": delta_max}),
               "seed": args.seed, "checkpoint": args.checkpoint, "gif": None if args.gif is None else str(args.gif),
               **totals}
    del summary["episodes"]  # the total is episodes_total; --episodes is per family (episodes_per_task)
    return summary


def print_summary(args: argparse.Namespace, summary: dict[str, Any], settings: Sequence[str],
                  columns: Sequence[tuple[str, str, int]]) -> None:
    """The whole summary as JSON with ``--json``, else the short text form with one row per family."""
    if args.json:
        print(output.dumps(summary))
    else:
        run_output.print_text(summary, settings, columns, "families")
