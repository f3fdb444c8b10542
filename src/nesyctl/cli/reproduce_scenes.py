"""`nesyctl reproduce --suite scenes`: the three methods x models x task families x N on the scene world.

Reads the options every family suite reads (:mod:`nesyctl.cli.family_reproduce`) and ``--delta-max``; ``--tasks``
names scene families, ``--phrasing`` is canonical (the program in plain words) or varied (held-out generated words).
"""

from __future__ import annotations

import argparse

from nesyctl.cli.family_reproduce import READS as FAMILY_READS
from nesyctl.cli.family_reproduce import family_options, run_family_suite

READS = FAMILY_READS | {"delta_max"}


def config_from_args(args: argparse.Namespace):
    from nesyctl.experiments.scene_suite import SceneSweepConfig

    return SceneSweepConfig(**family_options(args), delta_max=args.delta_max)


def handler(args: argparse.Namespace) -> int:
    from nesyctl.experiments.scene_report import write_scene_report
    from nesyctl.experiments.scene_suite import run_scene_sweep

    return run_family_suite(args, "scenes", config_from_args(args), run_scene_sweep, write_scene_report)
