"""Start a command, ``kill -9`` it once its results file holds enough rows: the resume tests' interruption."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

POLL_S = 0.02


def kill_after_rows(command: list[str], results: Path, rows: int, env: dict[str, str], timeout_s: float) -> int:
    """Run ``command``; SIGKILL it when ``results`` has ``rows`` lines; return the lines left behind."""
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and process.poll() is None:
        if results.exists() and results.read_text().count("\n") >= rows:
            break
        time.sleep(POLL_S)
    assert process.poll() is None, "the command finished before it could be killed; give it more work"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    return results.read_text().count("\n")
