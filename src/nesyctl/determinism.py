"""Bit-identical controller training on any x86-64 CPU: pin PyTorch's kernels and MKL's code path.

PyTorch picks its CPU kernels by the CPU's capability (AVX-512, AVX2, ...) and MKL its code path by
instruction set, so the same seeded training gives different float rounding, hence different weights, on
different CPUs (FACTS.md: three different sha256 on one AVX-512 machine alone). With
``ATEN_CPU_CAPABILITY=default`` (PyTorch's portable kernels) and ``MKL_CBWR=COMPATIBLE`` (MKL's conditional
numerical reproducibility, the SSE2 path) the bytes are the same whatever the CPU offers; training takes about
as long. Both are read when torch starts, so they must be set before ``import torch``.
"""

from __future__ import annotations

import os
import sys

PINNED = {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"}


def pin_cpu_kernels() -> bool:
    """Set the pins for this process; True if they take effect (torch not imported yet, or already pinned)."""
    if "torch" in sys.modules:
        return all(os.environ.get(name) == value for name, value in PINNED.items())
    os.environ.update(PINNED)
    return True
