"""Bit-identical controller training on any x86-64 CPU, Intel or AMD: pin PyTorch's kernels and MKL's code path.

PyTorch picks its CPU kernels by the CPU's capability (AVX-512, AVX2, ...) and MKL its code path by instruction
set and vendor, so the same seeded training rounds differently, hence gives different weights, on different
CPUs. ``ATEN_CPU_CAPABILITY=default`` (PyTorch's portable kernels) and ``MKL_CBWR=COMPATIBLE`` (MKL's SSE2 path
for its matrix products) fix both; they are read when torch starts, so they must be set before ``import torch``.

Pins alone are not enough; the trainer also keeps out of what no variable pins (measured under QEMU, which
can pose as an Intel or an AMD CPU, and with glibc's and numpy's FMA paths switched off):

- **Approximate instructions.** ``torch.sqrt`` on float32 calls MKL's vsSqrt, which even under
  ``MKL_CBWR=COMPATIBLE`` (documented as SSE2 *without* rcpps/rsqrtps) refines an ``rsqrtps`` estimate; that
  instruction's bits are the chip's own (Intel's SDM bounds only its relative error by 1.5 * 2**-12), so
  Intel's, AMD's and QEMU's differ. PyTorch's default Adam takes its square root that way; the fused Adam the
  trainer uses computes it with the exact ``sqrtps`` (:func:`nesyctl.controller.train.fit`).
- **libm.** glibc's ``cos``, ``pow``, ... and numpy's ``sin``/``cos`` round differently with and without FMA.
  The learning-rate schedule is evaluated with mpmath's integer arithmetic, the scene samples' directions
  without trigonometry; Adam's bias corrections ``1 - beta**t`` agree on both paths (checked for t <= 10**6).

What remains is IEEE 754 arithmetic, the same bits everywhere. Versions still matter: another torch, numpy or
MKL, or another architecture (ARM), may compute otherwise.
"""

from __future__ import annotations

import ctypes
import os
import platform
import sys
from pathlib import Path
from typing import Any

PINNED = {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"}
# what `nesyctl train` promises, and where it was checked (README, `nesyctl train --help` and its last line)
BYTES_PROMISE = ("the same bytes on any x86-64 CPU, Intel or AMD, with torch 2.13.0 (checked on an Intel Xeon "
                 "and an AMD EPYC, both with AVX-512, and, under QEMU, as Intel Haswell and AMD EPYC); another "
                 "torch or numpy, or an ARM CPU, may give other bytes")
# MKL's code-branch numbers (mkl_cbwr_get(MKL_CBWR_BRANCH)), named as MKL_CBWR takes them
MKL_BRANCHES = {1: "OFF", 2: "AUTO", 3: "COMPATIBLE", 4: "SSE2", 6: "SSSE3", 7: "SSE4_1", 8: "SSE4_2", 9: "AVX",
                10: "AVX2", 11: "AVX512_MIC", 12: "AVX512", 13: "AVX512_MIC_E1", 14: "AVX512_E1"}


def pin_cpu_kernels() -> bool:
    """Set the pins for this process; True if they take effect (torch not imported yet, or already pinned)."""
    if "torch" in sys.modules:
        return all(os.environ.get(name) == value for name, value in PINNED.items())
    os.environ.update(PINNED)
    return True


def pin_report() -> dict[str, Any]:
    """The CPU and which pins are in effect in this process, each read back from torch and MKL themselves.

    Imports torch: call it where training would run (after :func:`pin_cpu_kernels`, in a fresh process) to see
    what ``nesyctl train`` gets on this machine."""
    import torch

    capability = torch.backends.cpu.get_cpu_capability()
    branch = mkl_branch()
    return {"vendor": cpu_vendor(), "model": _cpuinfo("model name") or platform.processor() or platform.machine(),
            "variables": {name: os.environ.get(name) for name in PINNED}, "aten_cpu_capability": capability,
            "mkl_branch": branch,
            "took_effect": {"ATEN_CPU_CAPABILITY": capability == "DEFAULT", "MKL_CBWR": branch == "COMPATIBLE"}}


def cpu_vendor() -> str:
    """``GenuineIntel``, ``AuthenticAMD``, ... (x86), the implementer code on ARM, else the platform's word."""
    return _cpuinfo("vendor_id") or _cpuinfo("CPU implementer") or platform.processor() or "unknown"


def mkl_branch() -> str | None:
    """MKL's code branch as MKL itself reports it ("COMPATIBLE" once pinned); None without torch's MKL."""
    import torch

    library = Path(torch.__file__).parent / "lib" / "libtorch_cpu.so"  # MKL is linked into it statically
    try:
        getter = ctypes.CDLL(str(library)).mkl_serv_cbwr_get  # what mkl_cbwr_get calls
    except (OSError, AttributeError):
        return None
    getter.restype, getter.argtypes = ctypes.c_int, [ctypes.c_int]
    code = getter(1)  # MKL_CBWR_BRANCH
    return MKL_BRANCHES.get(code, str(code))


def _cpuinfo(field: str) -> str | None:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.split(":", 1)[0].strip() == field:
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None
