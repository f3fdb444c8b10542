"""Sweeps on Ray: cells played as Ray tasks, rows streamed back to the one writer.

``nesyctl reproduce --executor ray [--address ADDRESS]``. Each model gets one actor (so it loads once), and
each (method, model, relation) cell is a streaming call on its model's actor, which runs
:func:`nesyctl.experiments.playing.play_group` and yields its events as they happen. The driver stores each
event as it arrives, exactly as the local executor does, so the results folder stays single-writer,
resumable and ``kill -9`` safe. A server named by spec (``ollama:...``, ``openai:http://...``) is reached from
wherever its actor runs.

Without ``--address`` a local Ray instance is started with this machine's cores. An actor asks for one CPU
and gives llama.cpp that many threads (unless ``NESYCTL_LLM_THREADS`` says otherwise); an actor whose cells
are all done is released, so the next model's actor can start. Every node needs nesyctl installed.
"""

from __future__ import annotations

import os
import socket
from collections.abc import Iterator
from typing import Any

from nesyctl.errors import ConfigError
from nesyctl.experiments.grid import EpisodeSpec, SweepConfig
from nesyctl.experiments.playing import Event, cells_of, play_group

RAY_HINT = "pip install 'nesyctl[ray]'"
ACTOR_CPUS = 1
CONNECT_TIMEOUT_S = 5.0


def connect(address: str | None = None) -> Any:
    """The ``ray`` module, connected to the cluster at ``address`` or to a new local instance."""
    try:
        import ray
    except ImportError:
        raise ConfigError(f"--executor ray needs Ray, which is not installed: {RAY_HINT}") from None
    if not ray.is_initialized():
        if address:
            _check_listening(address)
        try:
            if address:
                ray.init(address=address, log_to_driver=False, include_dashboard=False)
            else:
                ray.init(num_cpus=os.cpu_count() or 1, log_to_driver=False, include_dashboard=False)
        except (ConnectionError, RuntimeError, ValueError) as error:
            first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
            raise ConfigError(f"cannot reach a Ray cluster at {address or 'this machine'} ({first}); start one "
                              "with `ray start --head`, or leave --address out for a local one") from None
    return ray


def _check_listening(address: str) -> None:
    """Fail in one line when nothing listens at ``[ray://]host:port`` (ray.init would retry for minutes)."""
    target = address.removeprefix("ray://")
    host, _, port = target.rpartition(":")
    if address == "auto" or not port:
        return
    if not port.isdigit() or not host:
        raise ConfigError(f"--address {address!r} is not host:port (e.g. 10.0.0.5:6379 or ray://10.0.0.5:10001)")
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as error:
        raise ConfigError(f"cannot reach a Ray cluster at {address} ({error.strerror or error}); start one "
                          "with `ray start --head`, or leave --address out for a local one") from None


class SweepWorker:
    """A Ray actor for one model: plays that model's cells (see the module docstring)."""

    def __init__(self, config: dict[str, Any], lockstep: int) -> None:
        import ray

        cpus = ray.get_runtime_context().get_assigned_resources().get("CPU", ACTOR_CPUS)
        os.environ.setdefault("NESYCTL_LLM_THREADS", str(max(1, int(cpus))))
        self.config, self.lockstep = SweepConfig.from_dict(config), lockstep

    def play(self, method: str, model: str, specs: list[EpisodeSpec]) -> Iterator[Event]:
        yield from play_group(self.config, method, model, specs, self.lockstep)


def play_groups(config: SweepConfig, groups: dict[tuple[str, str], list[EpisodeSpec]],
                lockstep: int) -> Iterator[Event]:
    """The events of every cell of ``groups``, in the order they finish on the cluster."""
    ray = connect()
    worker_class = ray.remote(num_cpus=ACTOR_CPUS)(SweepWorker)
    models = list(dict.fromkeys(model for _, model in groups))
    actors = {model: worker_class.remote(config.as_dict(), lockstep) for model in models}
    open_cells: dict[str, int] = {model: 0 for model in models}
    streams: dict[Any, str] = {}
    for (method, model), group in groups.items():
        for cell in cells_of(group):
            streams[actors[model].play.options(num_returns="streaming").remote(method, model, cell)] = model
            open_cells[model] += 1
    try:
        waiting = list(streams)
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            stream = ready[0]
            try:
                reference = next(stream)
            except StopIteration:
                model = streams[stream]
                open_cells[model] -= 1
                if not open_cells[model]:  # its cells are done: free its CPU for the next model's actor
                    ray.kill(actors.pop(model))
                continue
            yield _value(ray, reference)
            waiting.append(stream)
    finally:
        for actor in actors.values():
            ray.kill(actor)


def _value(ray: Any, reference: Any) -> Event:
    try:
        return ray.get(reference)
    except ray.exceptions.RayTaskError as error:  # a controller that cannot load stops the sweep, as locally
        raise error.as_instanceof_cause() from None
