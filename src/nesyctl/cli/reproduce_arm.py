"""`nesyctl reproduce --suite arm`: the three methods x models x task families x N on the arm world (MuJoCo).

Reads the options every family suite reads (:mod:`nesyctl.cli.family_reproduce`), ``--tasks`` naming arm
families. The camera's runs (``obs="pixels"`` in :class:`ArmSweepConfig`) are ``nesyctl run --env arm
--obs pixels`` and ``benchmarks/bench_arm.py``.
"""

from __future__ import annotations

import argparse

from nesyctl.cli.family_reproduce import READS as FAMILY_READS
from nesyctl.cli.family_reproduce import family_options, run_family_suite

READS = FAMILY_READS  # the family suites' options, no more


def config_from_args(args: argparse.Namespace):
    from nesyctl.experiments.arm_suite import ArmSweepConfig

    return ArmSweepConfig(**family_options(args))


def handler(args: argparse.Namespace) -> int:
    from nesyctl.experiments.arm_report import write_arm_report
    from nesyctl.experiments.arm_suite import run_arm_sweep

    return run_family_suite(args, "arm", config_from_args(args), run_arm_sweep, write_arm_report)
