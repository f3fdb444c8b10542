"""LoRA adapters as GGUF files that llama.cpp applies on top of a quantized base model.

A PEFT LoRA layer adds ``(alpha / r) * B @ A @ x`` to a linear layer ``W @ x``. llama.cpp reads the pair as
tensors ``<gguf name>.lora_a`` (shape r x in) and ``<gguf name>.lora_b`` (out x r) with the key
``adapter.lora.alpha``, the layout llama.cpp's own ``convert_lora_to_gguf.py`` writes. This module writes that
layout directly from the trained tensors, so no llama.cpp checkout is needed, and reads it back to start a run
from an existing adapter.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from nesyctl.errors import ConfigError

# Hugging Face module name -> GGUF tensor name, for the linear layers of one transformer block
HF_TO_GGUF = {
    "self_attn.q_proj": "attn_q", "self_attn.k_proj": "attn_k", "self_attn.v_proj": "attn_v",
    "self_attn.o_proj": "attn_output", "mlp.gate_proj": "ffn_gate", "mlp.up_proj": "ffn_up",
    "mlp.down_proj": "ffn_down",
}
# PEFT's saved names end in lora_A.weight; its live state_dict adds the adapter's name: lora_A.default.weight
_PEFT_NAME = re.compile(r"(?:.*\.)?layers\.(\d+)\.(\w+\.\w+)\.lora_([AB])(?:\.\w+)?\.weight$")


def gguf_tensor_name(peft_name: str) -> str:
    """``base_model.model.model.layers.3.mlp.up_proj.lora_A.weight`` -> ``blk.3.ffn_up.weight.lora_a``."""
    match = _PEFT_NAME.match(peft_name)
    if match is None or match.group(2) not in HF_TO_GGUF:
        raise ConfigError(f"cannot map LoRA tensor {peft_name!r} to a GGUF name; adapt only the linear layers "
                          f"{', '.join(HF_TO_GGUF)}")
    block, module, side = match.groups()
    return f"blk.{block}.{HF_TO_GGUF[module]}.weight.lora_{side.lower()}"


def write_lora_gguf(path: str | Path, tensors: Mapping[str, np.ndarray], alpha: float, architecture: str,
                    name: str, metadata: Mapping[str, str] | None = None) -> Path:
    """Write PEFT-named LoRA ``tensors`` as a llama.cpp adapter file at ``path`` (float16, sorted names);
    ``metadata`` holds extra string keys, e.g. ``{"nesyctl.specialization": ...}``."""
    import gguf

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = gguf.GGUFWriter(str(path), architecture)
    writer.add_type(gguf.GGUFType.ADAPTER)
    writer.add_string(gguf.Keys.Adapter.TYPE, "lora")
    writer.add_float32(gguf.Keys.Adapter.LORA_ALPHA, float(alpha))
    writer.add_name(name)
    for key, value in sorted((metadata or {}).items()):
        writer.add_string(key, value)
    for peft_name in sorted(tensors):
        writer.add_tensor(gguf_tensor_name(peft_name), np.ascontiguousarray(tensors[peft_name], dtype=np.float16))
    writer.write_header_to_file()
    writer.write_kv_data_to_file()
    writer.write_tensors_to_file()
    writer.close()
    return path


def read_lora_gguf(path: str | Path) -> tuple[dict[str, np.ndarray], float]:
    """The GGUF-named tensors (float32) and alpha of an adapter file written by :func:`write_lora_gguf`."""
    import gguf

    try:
        reader = gguf.GGUFReader(str(path))
        alpha = float(reader.fields[gguf.Keys.Adapter.LORA_ALPHA].contents())
        tensors = {tensor.name: np.array(tensor.data, dtype=np.float32) for tensor in reader.tensors}
    except Exception as error:  # gguf raises many kinds for a truncated or foreign file
        raise ConfigError(f"{path} is not a LoRA adapter GGUF file ({type(error).__name__}: {error}); pass an "
                          "adapter written by nesyctl specialize") from None
    return tensors, alpha


def load_lora_into(model, path: str | Path, alpha: float) -> None:
    """Set the LoRA weights of a PEFT ``model`` to the adapter at ``path``, which must have exactly its layers,
    modules, rank and ``alpha``; ConfigError otherwise."""
    import torch

    tensors, file_alpha = read_lora_gguf(path)
    state = {name: value for name, value in model.state_dict().items() if "lora_" in name}
    names = {gguf_tensor_name(name): name for name in state}
    shapes_match = all(name in tensors and tensors[name].shape == tuple(state[peft].shape)
                       for name, peft in names.items())
    if file_alpha != alpha or set(tensors) != set(names) or not shapes_match:
        raise ConfigError(f"the adapter {path} does not fit this run (alpha {file_alpha}, {len(tensors)} tensors; "
                          f"the run has alpha {alpha}, {len(names)}): pass the same --rank, --alpha and --first-layer "
                          "it was trained with")
    model.load_state_dict({peft: torch.from_numpy(tensors[name]) for name, peft in names.items()}, strict=False)
