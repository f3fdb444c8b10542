"""A structural check of a GGUF LoRA adapter file before llama.cpp reads it.

llama.cpp trusts the offsets and sizes in a GGUF file: a truncated or corrupt adapter can crash the process
instead of raising. This reads the header, the metadata and the tensor table with :mod:`struct` and checks
that the file is a LoRA adapter whose tensor data lies inside the file, so a bad file ends in one clear error.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO

from nesyctl.errors import ModelNotFoundError

SPECIALIZATION_KEY = "nesyctl.specialization"  # the prompt format an adapter was trained on (nesyctl specialize)
MAGIC = b"GGUF"
DEFAULT_ALIGNMENT = 32
_SCALARS = {0: "B", 1: "b", 2: "H", 3: "h", 4: "I", 5: "i", 6: "f", 7: "?", 10: "Q", 11: "q", 12: "d"}
_STRING, _ARRAY = 8, 9
_BYTES_PER_ELEMENT = {0: 4.0, 1: 2.0, 30: 2.0, 8: 34 / 32}  # F32, F16, BF16, Q8_0: the types adapters use
_MAX_COUNT = 1 << 24  # no field of an adapter file holds more entries than this; larger means corrupt


class _Corrupt(Exception):
    pass


def _read(handle: BinaryIO, fmt: str) -> tuple:
    size = struct.calcsize("<" + fmt)
    data = handle.read(size)
    if len(data) != size:
        raise _Corrupt("it ends inside its header")
    return struct.unpack("<" + fmt, data)


def _string(handle: BinaryIO) -> str:
    (length,) = _read(handle, "Q")
    if length > _MAX_COUNT:
        raise _Corrupt("a metadata string has an impossible length")
    data = handle.read(length)
    if len(data) != length:
        raise _Corrupt("it ends inside its metadata")
    return data.decode("utf-8", errors="replace")


def _value(handle: BinaryIO, kind: int) -> object:
    if kind == _STRING:
        return _string(handle)
    if kind == _ARRAY:
        item_kind, count = _read(handle, "IQ")
        if count > _MAX_COUNT:
            raise _Corrupt("a metadata array has an impossible length")
        return [_value(handle, item_kind) for _ in range(count)]
    if kind not in _SCALARS:
        raise _Corrupt(f"unknown metadata type {kind}")
    return _read(handle, _SCALARS[kind])[0]


def check_lora_adapter(path: Path) -> dict[str, object]:
    """The adapter's metadata, after checking its structure; a bad file raises ModelNotFoundError."""
    size = path.stat().st_size
    try:
        with path.open("rb") as handle:
            if handle.read(4) != MAGIC:
                raise _Corrupt("it is not a GGUF file")
            _version, n_tensors, n_kv = _read(handle, "IQQ")
            if n_tensors > _MAX_COUNT or n_kv > _MAX_COUNT:
                raise _Corrupt("its header counts are impossible")
            metadata = {}
            for _ in range(n_kv):
                key = _string(handle)
                (kind,) = _read(handle, "I")
                metadata[key] = _value(handle, kind)
            if metadata.get("general.type") != "adapter" or metadata.get("adapter.type") != "lora":
                raise _Corrupt("it is a GGUF file but not a LoRA adapter")
            tensors = []
            for _ in range(n_tensors):
                name = _string(handle)
                (n_dims,) = _read(handle, "I")
                if n_dims > 4:
                    raise _Corrupt(f"tensor {name} has {n_dims} dimensions")
                dims = _read(handle, "Q" * n_dims)
                kind, offset = _read(handle, "IQ")
                tensors.append((name, dims, kind, offset))
            alignment = int(metadata.get("general.alignment", DEFAULT_ALIGNMENT))
            data_start = -(-handle.tell() // alignment) * alignment
    except _Corrupt as problem:
        raise ModelNotFoundError(f"LoRA adapter {path} is unreadable: {problem}; write it again with "
                                 "`nesyctl specialize`") from None
    for name, dims, kind, offset in tensors:
        count = 1
        for dim in dims:
            count *= dim
        end = data_start + offset + int(count * _BYTES_PER_ELEMENT.get(kind, 0.0))
        if end > size:
            raise ModelNotFoundError(f"LoRA adapter {path} is truncated (tensor {name} ends past the file's "
                                     f"{size} bytes); write it again with `nesyctl specialize`")
    return metadata
