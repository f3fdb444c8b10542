"""`nesyctl specialize`: fine-tune a LoRA adapter for the relation prompt; the defaults rebuild the shipped one."""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from nesyctl.cli import checks, output
from nesyctl.errors import ConfigError

DEFAULT_OUT = {"relation": "runs/specialize/gemma3-270m-nesy.gguf",
               "program": "runs/specialize/gemma3-270m-nesy-program.gguf"}
INT_OPTIONS = ("examples", "hardening_examples", "extended_hardening_examples", "third_hardening_examples",
               "fourth_hardening_examples", "fifth_hardening_examples", "second_hardening_examples", "none_examples",
               "guard_contrast_examples", "compound_examples", "steps", "batch_size", "rank", "first_layer", "seed",
               "threads")
FLOAT_OPTIONS = ("learning_rate", "alpha", "dropout")


def add_parser(subparsers) -> None:
    from nesyctl.specialize.config import TASKS, SpecializeConfig

    defaults, program = SpecializeConfig(), SpecializeConfig.for_task("program")
    parser = subparsers.add_parser(
        "specialize", help="fine-tune a small model's LoRA adapter on generated instructions",
        description="Fine-tune LoRA adapters of a GGUF base model on the generator's bank split, in the prompt "
        "the symbolic layer sends, and write them as a llama.cpp adapter. With the defaults this rebuilds the "
        "adapter of gemma3-270m-nesy (about 1 h 40 min on a 2-core AVX2 CPU), with --task program its "
        "scene-program adapter. Every 20 steps the run's state is saved to OUT.resume.pt: run the same command again "
        "after a kill to resume. Needs: pip install 'nesyctl[specialize]'.")
    parser.add_argument("--task", choices=TASKS, default="relation",
                        help="the relation prompt (the paper's task, default) or the scene program prompt")
    parser.add_argument("--base", default=None, metavar="FILE.gguf",
                        help="base model file (default: the embedded gemma3-270m)")
    parser.add_argument("--init-adapter", default=None, metavar="FILE.gguf",
                        help="start from this adapter's weights (same --rank, --alpha, --first-layer) instead of "
                             "fresh ones: a further round on top of a trained adapter")
    parser.add_argument("--out", default=None, help=f"adapter file to write (default {DEFAULT_OUT['relation']}, "
                                                     f"or {DEFAULT_OUT['program']} with --task program)")
    for names, kind in ((INT_OPTIONS, int), (FLOAT_OPTIONS, checks.finite_float)):
        for name in names:
            parser.add_argument(f"--{name.replace('_', '-')}", type=kind, default=None,
                                help=f"default {getattr(defaults, name)} (relation task), "
                                     f"{getattr(program, name)} with --task program")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from nesyctl.specialize.config import SpecializeConfig
    from nesyctl.specialize.train import train_adapter

    given = {name: getattr(args, name) for name in (*INT_OPTIONS, *FLOAT_OPTIONS) if getattr(args, name) is not None}
    config = replace(SpecializeConfig.for_task(args.task), **given)
    out = args.out or DEFAULT_OUT[args.task]
    base = Path(args.base).expanduser() if args.base else _embedded_base()
    _check_gguf(base)
    init_adapter = Path(args.init_adapter).expanduser() if args.init_adapter else None
    if init_adapter:
        _check_gguf(init_adapter, "--init-adapter")
    checks.writable_file(Path(out))  # before hours of training, not after
    summary = train_adapter(base, out, config, log=lambda line: print(line, file=sys.stderr, flush=True),
                            init_adapter=init_adapter)
    print(output.dumps({"adapter": out, **summary}, sort_keys=True))
    print(f"use it: --model 'gguf:{base}?lora={out}'", file=sys.stderr)
    return 0


def _check_gguf(path: Path, option: str = "--base") -> None:
    if path.is_dir():
        raise ConfigError(f"{option} {path} is a folder; pass a .gguf file")
    try:
        with path.open("rb") as handle:
            magic = handle.read(4)
    except OSError as error:
        raise ConfigError(f"{option} {path}: cannot read it ({error.strerror or error}); pass a .gguf "
                          "file") from None
    if magic != b"GGUF":
        hint = "the embedded gemma3-270m, the default" if option == "--base" else "one nesyctl specialize wrote"
        raise ConfigError(f"{option} {path} is not a GGUF file; pass a .gguf file (e.g. {hint})")


def _embedded_base() -> Path:
    from nesyctl.llm.embedded import model_path

    return model_path("gemma3-270m")
