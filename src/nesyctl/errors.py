"""Errors a user can cause. The CLI prints them as one line (the message names the problem and the fix)."""

from __future__ import annotations


class NesyctlError(Exception):
    """Base class: a mistake in input, configuration or environment that the user can fix."""


class ConfigError(NesyctlError, ValueError):
    """A bad option or configuration value."""


class CheckpointError(NesyctlError):
    """A controller checkpoint that is missing, corrupt or does not match the configuration."""


class ModelNotFoundError(NesyctlError):
    """A model spec that names no available model, or a model file that is missing."""


class BackendUnavailableError(NesyctlError):
    """A language-model server that is down or stopped answering within its timeout."""


class NativeCrashError(NesyctlError):
    """Native code (llama.cpp) died by a signal on this machine, seen in a child process before it could
    take this process down."""


class RenderingUnavailableError(NesyctlError):
    """MuJoCo could not open an offscreen rendering context here (no EGL or OSMesa library)."""


class BackendTimeoutError(BackendUnavailableError):
    """One call got no answer within its timeout; unlike a server that is down, the next call may answer.

    The LLM policies treat it as an invalid output of that decision (hold, retry or keep the last valid
    decision); a plain ``BackendUnavailableError`` still ends the run's cell."""
