"""`nesyctl train`: train the delta controller; with the defaults it reproduces the shipped checkpoint."""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict

from nesyctl.env import DEFAULT_DELTA_MAX


def add_parser(subparsers) -> None:
    parser = subparsers.add_parser("train", help="train the neural delta controller on synthetic data",
                                   description="Train the delta controller (paper Sec. 3.5). With the defaults "
                                   "the result is byte-identical to the shipped checkpoint.")
    parser.add_argument("--out", default="runs/train/controller.npz", help="checkpoint path to write")
    parser.add_argument("--samples", type=int, default=200_000, help="synthetic samples N")
    parser.add_argument("--epochs", type=int, default=40)
    parser.add_argument("--batch-size", type=int, default=1024)
    parser.add_argument("--learning-rate", type=float, default=3e-3)
    parser.add_argument("--regularization", type=float, default=0.0, help="lambda of Eq. 25")
    parser.add_argument("--alpha", type=float, default=1.0, help="step-size factor of Eq. 21-23")
    parser.add_argument("--near-goal-fraction", type=float, default=0.5,
                        help="share of samples drawn near the goal line (0 = the paper's uniform data)")
    parser.add_argument("--delta-max", type=float, default=DEFAULT_DELTA_MAX, help="output bound in px")
    parser.add_argument("--encoding", choices=("onehot", "scalar"), default="onehot")
    parser.add_argument("--hidden", default="128,128", help="hidden layer widths, comma-separated")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from nesyctl.controller import checkpoint
    from nesyctl.controller.model import ControllerConfig
    from nesyctl.controller.train import TrainConfig, train_controller
    from nesyctl.errors import ConfigError

    try:
        hidden = tuple(int(width) for width in args.hidden.split(","))
    except ValueError:
        raise ConfigError(f"--hidden takes comma-separated integers like 128,128, got {args.hidden!r}") from None
    config = ControllerConfig(hidden_sizes=hidden, encoding=args.encoding, delta_max=args.delta_max)
    train_config = TrainConfig(samples=args.samples, epochs=args.epochs, batch_size=args.batch_size,
                               learning_rate=args.learning_rate, regularization=args.regularization,
                               alpha=args.alpha, near_goal_fraction=args.near_goal_fraction, seed=args.seed)

    def progress(epoch: int, loss: float) -> None:
        if not args.json:
            print(f"epoch {epoch + 1:3d}/{train_config.epochs}  loss {loss:.3e}", file=sys.stderr, flush=True)

    result = train_controller(config, train_config, on_epoch=progress)
    path = checkpoint.save_controller(result.model, args.out, metadata={"train_config": asdict(train_config)})
    digest = checkpoint.sha256(path)
    shipped = checkpoint.DEFAULT_CHECKPOINT.is_file() and checkpoint.sha256() == digest
    summary = {"checkpoint": str(path), "sha256": digest, "identical_to_shipped": shipped,
               **result.summary(), "controller_config": config.as_dict()}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"wrote {path} in {result.seconds:.1f} s: validation error {result.validation_mae_px:.3f} px, "
              f"sha256 {digest[:16]}, identical to the shipped checkpoint: {'yes' if shipped else 'no'}")
    return 0
