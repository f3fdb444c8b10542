"""`nesyctl reproduce`: run the paper's sweep (methods x models x tasks x N episodes), then write its report.

Results go to ``--out`` one line per finished episode; running the same command again resumes.
``--suite NAME`` runs another experiment suite instead: each is a module ``nesyctl.cli.reproduce_NAME`` with a
``handler(args)`` and ``READS``, the shared options it reads (the paper's suite is this module's own handler
and reads them all); an option given with another value than its default that the suite does not read is
refused in one line before any work.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from pathlib import Path
from typing import Any

from nesyctl.cli import checks
from nesyctl.env import DEFAULT_DELTA_MAX, DEFAULT_HORIZON, PRESETS
from nesyctl.errors import ConfigError
from nesyctl.experiments.grid import (
    DEFAULT_MODELS,
    METHODS,
    PAPER_EPISODES,
    PAPER_METHODS,
    PHRASINGS,
    QUICK_EPISODES,
    REPLANS,
    SweepConfig,
)
from nesyctl.relations import RELATIONS

ALL = "all"
SUITES = ("paper", "robustness", "scenes", "arm")  # another suite: its name and a module nesyctl.cli.reproduce_<name>
RUNS_DIR = Path("runs")
EXIT_PARTIAL = 1  # some cells failed (model missing, server down); the rest is saved and reported


def _csv(text: str) -> tuple[str, ...]:
    return tuple(item.strip() for item in text.split(",") if item.strip())


def _tasks(text: str) -> tuple[str, ...]:
    return RELATIONS if text.strip() == ALL else _csv(text)


class _Models(argparse.Action):
    """``--model M`` (as `nesyctl run` spells it) and ``--models A,B``: either repeatable, comma-separated,
    both adding to one list."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        values = _csv(values)
        if not values:
            raise argparse.ArgumentError(self, "names no model; pass a spec, e.g. --model smollm2 "
                                               "(see `nesyctl models`)")
        setattr(namespace, self.dest, (*(getattr(namespace, self.dest) or ()), *values))


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "reproduce", help="run the paper's experiment grid and write its tables and figures",
        description="Run methods x models x tasks x N episodes with shared start states, save every episode "
                    "as it ends (re-run to resume), then write DIR/report/.")
    parser.add_argument("--suite", choices=SUITES, default="paper",
                        help="which experiment: 'paper' (default, the paper's grid), 'robustness' (sensor "
                             "noise, dropout, pixels, failing models; docs/robustness.md), 'scenes' (many "
                             "objects, goal programs; docs/scenes.md) or 'arm' (a Fetch arm in MuJoCo; docs/arm.md)")
    parser.add_argument("--model", "--models", dest="models", action=_Models, default=None, metavar="M",
                        help="a model spec for the LLM methods, repeatable, or several comma-separated (default "
                             f"{','.join(DEFAULT_MODELS)}; e.g. ollama:mistral, openai:http://host:port/v1#model)")
    parser.add_argument("--model-option", type=checks.model_option, action="append", metavar="KEY=VALUE",
                        help="a backend option of every model, e.g. n_threads=1, n_ctx=8192 or timeout_s=120 "
                             "(repeatable; see `nesyctl models`; default none); recorded in manifest.json and "
                             "part of the config a resumed run must match")
    parser.add_argument("--methods", type=_csv, default=PAPER_METHODS,
                        help=f"comma-separated, from {','.join(METHODS)} (default {','.join(PAPER_METHODS)})")
    parser.add_argument("--tasks", type=_tasks, default=RELATIONS,
                        help=f"comma-separated relations (task families with --suite scenes) or '{ALL}' "
                             f"(default {ALL})")
    parser.add_argument("--episodes", type=checks.episode_count, default=None,
                        help=f"episodes per cell (default {PAPER_EPISODES}, the paper's N; "
                             f"{QUICK_EPISODES} with --quick)")
    parser.add_argument("--preset", choices=PRESETS, default="benchmark",
                        help="start states: 'benchmark' (default; feasible, unsolved) or 'paper' (uniform)")
    parser.add_argument("--phrasing", choices=PHRASINGS, default="canonical",
                        help="'canonical' (default; the paper's sentences) or 'varied' (held-out paraphrases)")
    parser.add_argument("--seed", type=checks.seed, default=0,
                        help="base seed; episode i uses seed + i (default 0)")
    parser.add_argument("--delta-max", type=checks.finite_float, default=DEFAULT_DELTA_MAX,
                        help=f"action bound in px (default {DEFAULT_DELTA_MAX:g})")
    parser.add_argument("--horizon", type=checks.horizon, default=DEFAULT_HORIZON,
                        help=f"steps per episode before truncation (default {DEFAULT_HORIZON})")
    parser.add_argument("--replan", choices=REPLANS, default="every_step",
                        help="when the LLM methods query the model (default every_step, as the paper)")
    parser.add_argument("--out", type=Path, default=None,
                        help="results folder (default runs/reproduce-<preset>-<phrasing>[-quick])")
    parser.add_argument("--quick", action="store_true",
                        help=f"smoke run: {QUICK_EPISODES} episodes per cell unless --episodes is given")
    parser.add_argument("--lockstep", type=checks.positive_int, default=None, metavar="N",
                        help="LLM-method episodes played side by side, their model calls batched (default "
                             "32; 1: one at a time, the order of the original runner; the paper suite)")
    parser.add_argument("--executor", choices=("local", "ray"), default="local",
                        help="'local' (default: this process) or 'ray' (cells as Ray tasks, one actor per "
                             "model; pip install 'nesyctl[ray]'); the paper suite")
    parser.add_argument("--address", default=None,
                        help="with --executor ray: a running cluster's address (default: a new local one)")
    parser.add_argument("--no-report", action="store_true", help="skip writing DIR/report/ at the end (default: "
                                                                 "write it)")
    parser.set_defaults(func=handler, defaults=vars(parser.parse_args([])))


def check_reads(args: argparse.Namespace, reads: frozenset[str]) -> None:
    """Refuse, in one line, an option given to a suite that does not read it."""
    for dest in sorted(set(args.defaults) - reads - {"suite"}):
        if getattr(args, dest) != args.defaults[dest]:
            flag = "--" + dest.replace("_", "-")
            hint = " (its cells run in this process)" if dest in ("executor", "address", "lockstep") else ""
            raise ConfigError(f"{flag} is not an option of --suite {args.suite}{hint}; drop it, or run the paper "
                              "suite")


def config_from_args(args: argparse.Namespace) -> SweepConfig:
    episodes = args.episodes
    if episodes is None:
        episodes = QUICK_EPISODES if args.quick else PAPER_EPISODES
    models = DEFAULT_MODELS if args.models is None else args.models
    return SweepConfig(models=tuple(models), methods=tuple(args.methods), relations=tuple(args.tasks),
                       episodes=episodes, preset=args.preset, phrasing=args.phrasing,
                       seed=args.seed, delta_max=args.delta_max, horizon=args.horizon, replan=args.replan,
                       model_options=checks.model_options(args.model_option))


def check_models(specs: tuple[str, ...], options: dict[str, Any]) -> None:
    """Every model of a suite can load and takes ``options`` (``--model-option``), checked without loading any,
    so that a typo fails in one line before the grid starts, not as one failed cell per model."""
    from nesyctl.llm import check_spec
    from nesyctl.llm.embedded import EMBEDDED_MODELS
    from nesyctl.llm.llamacpp import LlamaCppBackend
    from nesyctl.llm.openai_compat import OpenAICompatBackend
    from nesyctl.llm.registry import GGUF_PREFIX

    for spec in specs:
        check_spec(spec)
        in_process = spec in EMBEDDED_MODELS or spec.partition(":")[0] == GGUF_PREFIX
        (LlamaCppBackend if in_process else OpenAICompatBackend).parse_options(spec, options)


def default_out(args: argparse.Namespace) -> Path:
    return RUNS_DIR / f"reproduce-{args.preset}-{args.phrasing}{'-quick' if args.quick else ''}"


def handler(args: argparse.Namespace) -> int:
    if args.suite != "paper":
        suite = importlib.import_module(f"nesyctl.cli.reproduce_{args.suite}")
        check_reads(args, suite.READS)
        return int(suite.handler(args))
    from nesyctl.experiments.report import write_report
    from nesyctl.experiments.runner import run_sweep

    if args.models == ():
        raise ConfigError("--models names no model; pass comma-separated specs, e.g. --models smollm2")
    config = config_from_args(args)
    check_models(config.models, config.model_options)  # a bad model or option fails now, not after the grid
    out = checks.writable_folder(args.out or default_out(args))
    if args.address and args.executor != "ray":
        raise ConfigError("--address names a Ray cluster; add --executor ray")
    lockstep = {} if args.lockstep is None else {"lockstep": args.lockstep}
    outcome = run_sweep(config, out, command_line=["nesyctl", *sys.argv[1:]], progress_stream=sys.stderr,
                        executor=args.executor, address=args.address, **lockstep)
    return finish_sweep(args, outcome, out, write_report)


def finish_sweep(args: argparse.Namespace, outcome: Any, out: Path, report: Any) -> int:
    """Print what a sweep ran, write its report (``report(out)``) unless ``--no-report``; the exit status
    (EXIT_PARTIAL when a cell failed)."""
    print(f"{outcome.ran} episodes run, {outcome.skipped} already saved, {len(outcome.failed_cells)} cells "
          f"failed, {outcome.elapsed_s:.1f} s; results in {out}")
    if not args.no_report:
        files = report(out)
        print(f"report: {files.index}")
    return EXIT_PARTIAL if outcome.failed_cells else 0
