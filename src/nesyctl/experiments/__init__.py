"""Experiments: the paper's sweep (grid), its durable results folder (store), the runner and the report.

``run_sweep(SweepConfig(...), out_dir)`` plays every pending episode into ``out_dir``;
``write_report(out_dir)`` turns the stored rows into the paper's tables and figures.
"""

from nesyctl.experiments.grid import SweepConfig
from nesyctl.experiments.report import write_report
from nesyctl.experiments.runner import run_sweep

__all__ = ["SweepConfig", "run_sweep", "write_report"]
