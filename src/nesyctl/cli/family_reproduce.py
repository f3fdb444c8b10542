"""`nesyctl reproduce --suite scenes | arm`: what the suites over task families share (options, run, report).

A family suite (:mod:`nesyctl.experiments.family_suite`) reads these options of the paper's suite: ``--models``
(default: the embedded default model only), ``--methods`` (a subset of dl, llm, llm+dl; default all three),
``--tasks`` (the world's families, or all), ``--episodes`` (per cell; default 20, 2 with ``--quick``),
``--phrasing``, ``--seed``, ``--model-option`` (every model's backend), ``--out`` and ``--no-report``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from nesyctl.cli import checks
from nesyctl.cli.reproduce import RUNS_DIR, check_models, finish_sweep
from nesyctl.errors import ConfigError
from nesyctl.relations import RELATIONS

READS = frozenset({"models", "methods", "tasks", "episodes", "phrasing", "seed", "quick", "out", "no_report",
                   "model_option"})


def family_options(args: argparse.Namespace) -> dict[str, Any]:
    """The fields of a family sweep's config that the shared options give."""
    from nesyctl.experiments.family_suite import DEFAULT_MODELS, EPISODES, METHODS, QUICK_EPISODES
    from nesyctl.experiments.grid import PAPER_METHODS

    methods = METHODS if tuple(args.methods) == PAPER_METHODS else tuple(args.methods)
    families = () if tuple(args.tasks) == RELATIONS else tuple(args.tasks)  # "all" (the default): every family
    if args.models == ():
        raise ConfigError("--models names no model; pass comma-separated specs, e.g. --models smollm2")
    episodes = args.episodes or (QUICK_EPISODES if args.quick else EPISODES)
    return {"models": tuple(args.models or DEFAULT_MODELS), "methods": methods, "families": families,
            "episodes": episodes, "phrasing": args.phrasing, "seed": args.seed,
            "model_options": checks.model_options(args.model_option)}


def default_out(args: argparse.Namespace, suite: str) -> Path:
    return RUNS_DIR / f"reproduce-{suite}-{args.phrasing}{'-quick' if args.quick else ''}"


def run_family_suite(args: argparse.Namespace, suite: str, config: Any, sweep: Callable[..., Any],
                     report: Callable[[Path], Any]) -> int:
    """Check the models, ``sweep(config, out, ...)`` into ``--out`` (default by ``suite``), then ``report(out)``
    unless ``--no-report``; the exit status (EXIT_PARTIAL when a cell failed)."""
    check_models(config.models, config.model_options)
    out = checks.writable_folder(args.out or default_out(args, suite))
    outcome = sweep(config, out, command_line=["nesyctl", *sys.argv[1:]], progress_stream=sys.stderr)
    return finish_sweep(args, outcome, out, report)
