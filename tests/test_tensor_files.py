"""Safetensors files whose bytes depend only on their content (softgrasp_gym.tensor_files)."""

from __future__ import annotations

import json
import struct

import torch
from safetensors.torch import load

from softgrasp_gym.tensor_files import HEADER_ALIGNMENT, canonical_header, save_tensors


def _file(header: dict, buffer: bytes) -> bytes:
    text = json.dumps(header).encode()
    return struct.pack("<Q", len(text)) + text + buffer


def test_metadata_in_any_order_gives_the_same_bytes():
    tensors = {"w": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]}}
    buffer = struct.pack("<2f", 1.0, 2.0)
    a = _file({"__metadata__": {"format": "pt", "arch": "gru", "layout": "averta17"}, **tensors}, buffer)
    b = _file({**tensors, "__metadata__": {"layout": "averta17", "format": "pt", "arch": "gru"}}, buffer)
    assert a != b
    assert canonical_header(a) == canonical_header(b)
    (length,) = struct.unpack("<Q", canonical_header(a)[:8])
    assert length % HEADER_ALIGNMENT == 0
    assert canonical_header(a).endswith(buffer)  # the tensor bytes are untouched


def test_saved_tensors_load_back_equal_with_their_metadata():
    tensors = {"b": torch.arange(5, dtype=torch.float16), "a": torch.eye(3)}
    data = save_tensors(tensors, {"format": "pt", "arch": "gru", "layout": "averta17"})
    assert data == save_tensors(dict(reversed(list(tensors.items()))), {"layout": "averta17", "arch": "gru", "format": "pt"})
    loaded = load(data)
    assert set(loaded) == set(tensors)
    for name, tensor in tensors.items():
        assert torch.equal(loaded[name], tensor) and loaded[name].dtype == tensor.dtype
    (length,) = struct.unpack("<Q", data[:8])
    assert json.loads(data[8 : 8 + length])["__metadata__"] == {"arch": "gru", "format": "pt", "layout": "averta17"}
