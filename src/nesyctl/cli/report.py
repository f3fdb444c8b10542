"""`nesyctl report DIR`: rebuild the tables and figures of a `nesyctl reproduce` folder from its results."""

from __future__ import annotations

import argparse
from pathlib import Path

from nesyctl.errors import ConfigError


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report", help="rebuild DIR/report/ (tables, figures, report.md) from DIR/results.jsonl",
        description="Write Table 1, Table 2, the ablation and a cost table (Markdown, CSV, LaTeX), every "
                    "figure (PNG) and report.md into DIR/report/, from the stored episodes alone.")
    parser.add_argument("directory", type=Path, help="a folder written by `nesyctl reproduce`")
    parser.set_defaults(func=handler)


def handler(args: argparse.Namespace) -> int:
    from nesyctl.experiments.suites import write_suite_report

    if not args.directory.is_dir():
        raise ConfigError(f"{args.directory} is not a folder; pass the --out folder of `nesyctl reproduce`")
    files = write_suite_report(args.directory)  # the paper's report, or that of the folder's suite
    animations = len(getattr(files, "animations", []) or [])
    print(f"{len(files.tables)} tables, {len(files.figures)} figures and {animations} animations; open {files.index}")
    return 0
