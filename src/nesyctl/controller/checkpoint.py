"""Controller checkpoints: weights and config in one .npz file, loaded without executing pickled code."""

from __future__ import annotations

import hashlib
import json
import zipfile
from pathlib import Path

import numpy as np
import torch

from nesyctl.controller.model import ControllerConfig, DeltaController
from nesyctl.errors import CheckpointError

FORMAT = "nesyctl-controller-v1"
DEFAULT_CHECKPOINT = Path(__file__).with_name("default.npz")  # shipped, reproduced by `nesyctl train`
_FIXED_TIME = (1980, 1, 1, 0, 0, 0)
_RETRAIN = "retrain it with `nesyctl train --out PATH` or omit --checkpoint to use the shipped one"


def save_controller(model: DeltaController, path: str | Path, metadata: dict | None = None) -> Path:
    """Write weights (float32 arrays) and a JSON header with the config and free metadata."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = {"format": FORMAT, "config": model.config.as_dict(), "metadata": metadata or {}}
    arrays = {name: tensor.detach().cpu().numpy() for name, tensor in model.state_dict().items()}
    arrays["header"] = np.array(json.dumps(header, sort_keys=True))
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_STORED) as archive:  # the .npz layout
        for name in sorted(arrays):
            entry = zipfile.ZipInfo(f"{name}.npy", date_time=_FIXED_TIME)  # same weights -> same bytes
            with archive.open(entry, "w") as handle:
                np.lib.format.write_array(handle, arrays[name], allow_pickle=False)
    return path


def read_header(path: str | Path) -> dict:
    """The checkpoint's JSON header (format, config, metadata)."""
    return _read(Path(path))[0]


def read_checkpoint(path: str | Path) -> tuple[dict, dict[str, np.ndarray]]:
    """Header and weight arrays of a checkpoint, checked (CheckpointError for a missing or corrupt file)."""
    return _read(Path(path))


def load_controller(path: str | Path | None = None, expect_delta_max: float | None = None) -> DeltaController:
    """Load a checkpoint (the shipped default when path is None), refusing a missing, corrupt or mismatched file."""
    path = Path(path) if path is not None else DEFAULT_CHECKPOINT
    header, arrays = _read(path)
    try:
        config = ControllerConfig(**header["config"])
        model = DeltaController(config)
        model.load_state_dict({name: torch.from_numpy(array) for name, array in arrays.items()})
    except (TypeError, KeyError, RuntimeError, ValueError) as error:
        first = str(error).strip().splitlines()[0]
        raise CheckpointError(f"controller checkpoint {path} does not match the model ({first}); {_RETRAIN}") from None
    if expect_delta_max is not None and abs(config.delta_max - expect_delta_max) > 1e-9:
        raise CheckpointError(
            f"controller checkpoint {path} was trained for delta_max={config.delta_max:g} px but the run uses "
            f"{expect_delta_max:g}; pass a matching --delta-max or train one with `nesyctl train --delta-max "
            f"{expect_delta_max:g} --out PATH`")
    model.eval()
    return model


def sha256(path: str | Path | None = None) -> str:
    return hashlib.sha256(Path(path or DEFAULT_CHECKPOINT).read_bytes()).hexdigest()


def _read(path: Path) -> tuple[dict, dict[str, np.ndarray]]:
    if not path.is_file():
        raise CheckpointError(f"controller checkpoint not found: {path}; {_RETRAIN}")
    try:
        with np.load(path, allow_pickle=False) as archive:
            header = json.loads(str(archive["header"]))
            arrays = {name: archive[name] for name in archive.files if name != "header"}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError, json.JSONDecodeError) as error:
        raise CheckpointError(f"controller checkpoint {path} is corrupt or not a nesyctl checkpoint "
                              f"({type(error).__name__}); {_RETRAIN}") from None
    if header.get("format") != FORMAT:
        raise CheckpointError(f"controller checkpoint {path} has format {header.get('format')!r}, "
                              f"expected {FORMAT!r}; {_RETRAIN}")
    return header, arrays
