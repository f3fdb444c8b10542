"""The `nesyctl run` options of an imperfect world: the sensor, the state estimator, a failing language model.

    nesyctl run --method dl --noise 10 --filter kalman
    nesyctl run --method dl --obs pixels --pixel-noise 20 --blur 1
    nesyctl run --method llm+dl --fault-rate 0.3 --on-invalid keep_last --retries 1

With none of them given, `nesyctl run` behaves exactly as before (a perfect state sensor and a model that
never fails); the `--json` line keeps its keys and adds these options and the measured reading and estimate
errors (px) and injected faults.
"""

from __future__ import annotations

import argparse
from typing import Any

from nesyctl.errors import ConfigError

LLM_METHODS = ("llm", "llm+dl")


def _kinds(text: str) -> tuple[str, ...]:
    return tuple(item.strip() for item in text.split(",") if item.strip())


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from nesyctl.estimation import FILTERS
    from nesyctl.llm.faults import FAULT_KINDS, ON_INVALID
    from nesyctl.wrappers import OBSERVATIONS

    group = parser.add_argument_group("sensor, estimator and failing model (docs/robustness.md)")
    group.add_argument("--obs", choices=OBSERVATIONS, default="state",
                       help="what the policy observes: the state (default) or the camera image ('pixels')")
    group.add_argument("--noise", type=float, default=0.0, metavar="SIGMA",
                       help="Gaussian noise on every state coordinate, sigma in px (default 0)")
    group.add_argument("--bias", type=float, default=0.0, metavar="PX", help="constant offset on every coordinate")
    group.add_argument("--quantization", type=float, default=0.0, metavar="PX",
                       help="report positions on a grid of PX (default 0: none)")
    group.add_argument("--dropout", type=float, default=0.0, metavar="P",
                       help="probability that a step repeats the last observation (default 0)")
    group.add_argument("--pixel-noise", type=float, default=0.0, metavar="LEVEL",
                       help="with --obs pixels: per-pixel intensity noise, std in levels of 255")
    group.add_argument("--blur", type=float, default=0.0, metavar="PX",
                       help="with --obs pixels: Gaussian blur, sigma in image px")
    group.add_argument("--filter", choices=FILTERS, default="none",
                       help="state estimator: none (default) or kalman (filterpy, the default estimator)")
    group.add_argument("--fault-rate", type=float, default=0.0, metavar="P",
                       help="LLM methods: probability that a model call fails (default 0)")
    group.add_argument("--fault-kinds", type=_kinds, default=FAULT_KINDS,
                       help=f"comma-separated, from {','.join(FAULT_KINDS)} (default all, uniformly)")
    group.add_argument("--on-invalid", choices=ON_INVALID, default="hold",
                       help="LLM methods, when the answer stays invalid: hold still (default) or keep_last")
    group.add_argument("--retries", type=int, default=0,
                       help="LLM methods: ask again this many times after an invalid answer (default 0)")


def sensor_and_faults(args: argparse.Namespace) -> tuple[Any, Any]:
    """The SensorConfig and FaultConfig (or None) the options ask for; bad values are ConfigErrors."""
    from nesyctl.llm.faults import FaultConfig
    from nesyctl.wrappers import SensorConfig

    sensor = SensorConfig(obs=args.obs, noise=args.noise, bias=args.bias, quantization=args.quantization,
                          dropout=args.dropout, pixel_noise=args.pixel_noise, blur=args.blur)
    if args.retries < 0:
        raise ConfigError(f"--retries must be >= 0, got {args.retries}")
    faults = None
    if args.fault_rate:
        if args.method not in LLM_METHODS:
            raise ConfigError(f"--method {args.method} asks no language model; --fault-rate needs llm or llm+dl")
        faults = FaultConfig(rate=args.fault_rate, kinds=tuple(args.fault_kinds), seed=args.seed)
    return sensor, faults


def summary(args: argparse.Namespace) -> dict[str, Any]:
    """The options, as keys of the `--json` line."""
    return {"obs": args.obs, "noise": args.noise, "bias": args.bias, "quantization": args.quantization,
            "dropout": args.dropout, "pixel_noise": args.pixel_noise, "blur": args.blur, "filter": args.filter,
            "fault_rate": args.fault_rate, "fault_kinds": list(args.fault_kinds), "on_invalid": args.on_invalid,
            "retries": args.retries}
