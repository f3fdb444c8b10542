"""`nesyctl specialize`: fine-tune a LoRA adapter for the relation prompt; the defaults rebuild the shipped one."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

DEFAULT_OUT = "runs/specialize/gemma3-270m-nesy.gguf"
INT_OPTIONS = ("examples", "hardening_examples", "steps", "batch_size", "rank", "first_layer", "seed", "threads")
FLOAT_OPTIONS = ("learning_rate", "alpha", "dropout")


def add_parser(subparsers) -> None:
    from nesyctl.specialize.config import SpecializeConfig

    defaults = SpecializeConfig()
    parser = subparsers.add_parser(
        "specialize", help="fine-tune a small model's LoRA adapter on generated instructions",
        description="Fine-tune LoRA adapters of a GGUF base model on the generator's bank split, in the prompt "
        "the symbolic layer sends, and write them as a llama.cpp adapter. With the defaults this rebuilds the "
        "adapter of gemma3-270m-nesy (about 25 min on 2 cores). Needs: pip install 'nesyctl[specialize]'.")
    parser.add_argument("--base", default=None, metavar="FILE.gguf",
                        help="base model file (default: the embedded gemma3-270m)")
    parser.add_argument("--out", default=DEFAULT_OUT, help="adapter file to write")
    for names, kind in ((INT_OPTIONS, int), (FLOAT_OPTIONS, float)):
        for name in names:
            parser.add_argument(f"--{name.replace('_', '-')}", type=kind, default=getattr(defaults, name))
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from nesyctl.specialize.config import SpecializeConfig
    from nesyctl.specialize.train import train_adapter

    config = SpecializeConfig(**{name: getattr(args, name) for name in (*INT_OPTIONS, *FLOAT_OPTIONS)})
    base = Path(args.base) if args.base else _embedded_base()
    summary = train_adapter(base, args.out, config, log=lambda line: print(line, file=sys.stderr, flush=True))
    print(json.dumps({"adapter": args.out, **summary}, sort_keys=True))
    print(f"use it: --model 'gguf:{base}?lora={args.out}'", file=sys.stderr)
    return 0


def _embedded_base() -> Path:
    from nesyctl.llm.embedded import model_path

    return model_path("gemma3-270m")
