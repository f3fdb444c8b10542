"""`nesyctl reproduce --suite robustness`: sensor noise, dropout, pixels and a failing model, then the report.

Reads the options it shares with the paper's suite: ``--models`` (default: the embedded default model only),
``--methods`` (a subset of dl, llm+dl, llm), ``--tasks``, ``--episodes`` (every cell; default 200 for DL-only,
50 for LLM+DL, 10 for LLM-only), ``--seed``, ``--preset``, ``--delta-max``, ``--horizon``, ``--replan``,
``--model-option`` (every model's backend), ``--quick``, ``--out`` and ``--no-report``. ``--phrasing varied`` is
not part of this suite.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from nesyctl.cli import checks
from nesyctl.cli.reproduce import RUNS_DIR, check_models, finish_sweep
from nesyctl.errors import ConfigError

READS = frozenset({"models", "methods", "tasks", "episodes", "seed", "preset", "delta_max", "horizon", "replan",
                   "quick", "out", "no_report", "phrasing", "model_option"})  # phrasing: refused with its own reason


def config_from_args(args: argparse.Namespace):
    from nesyctl.experiments.robustness import METHODS, RobustnessConfig
    from nesyctl.llm import DEFAULT_MODEL

    if args.phrasing != "canonical":
        raise ConfigError("--phrasing varied is not part of the robustness suite; drop it (the suite uses the "
                          "paper's canonical instructions)")
    methods = tuple(m for m in args.methods if m in METHODS)
    extra = [m for m in args.methods if m not in METHODS]
    if extra:
        raise ConfigError(f"the robustness suite runs {', '.join(METHODS)}; drop {', '.join(extra)} from --methods")
    models = (DEFAULT_MODEL,) if args.models is None else args.models
    options = {"models": tuple(models), "methods": methods, "relations": tuple(args.tasks),
               "seed": args.seed, "preset": args.preset, "delta_max": args.delta_max, "horizon": args.horizon,
               "replan": args.replan, "model_options": checks.model_options(args.model_option)}
    if args.episodes is not None:
        options.update(dl_episodes=args.episodes, llm_dl_episodes=args.episodes, llm_episodes=args.episodes)
    return RobustnessConfig.quick(**options) if args.quick else RobustnessConfig(**options)


def default_out(args: argparse.Namespace) -> Path:
    return RUNS_DIR / f"reproduce-robustness{'-quick' if args.quick else ''}"


def handler(args: argparse.Namespace) -> int:
    from nesyctl.experiments.robustness_report import write_robustness_report
    from nesyctl.experiments.robustness_runner import run_robustness

    config = config_from_args(args)
    check_models(config.models, config.model_options)
    out = args.out or default_out(args)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file; pass a folder")
    outcome = run_robustness(config, out, command_line=["nesyctl", *sys.argv[1:]], progress_stream=sys.stderr)
    return finish_sweep(args, outcome, out, write_robustness_report)
