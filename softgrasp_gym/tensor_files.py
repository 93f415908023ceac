"""Safetensors bytes that depend only on their content.

``safetensors.torch.save`` writes the header's ``__metadata__`` map in a hash order that
changes from process to process, so one state dict saved twice gives two files (and two
sha256) for the same weights. :func:`save_tensors` rewrites the header with sorted keys and
no white space (padded with spaces to 8 bytes, as the format requires); the tensor bytes and
their offsets are untouched, so any safetensors reader loads the result.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Mapping

HEADER_ALIGNMENT = 8  # bytes: safetensors aligns the data buffer after the header


def canonical_header(data: bytes) -> bytes:
    """``data`` (a safetensors file) with its JSON header in canonical form."""
    (length,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8 : 8 + length])
    text = json.dumps(header, sort_keys=True, separators=(",", ":")).encode()
    text += b" " * (-len(text) % HEADER_ALIGNMENT)
    return struct.pack("<Q", len(text)) + text + data[8 + length :]


def save_tensors(tensors: Mapping, metadata: Mapping[str, str]) -> bytes:
    """``safetensors.torch.save(tensors, metadata)`` with a canonical header: equal tensors
    and metadata give equal bytes."""
    from safetensors.torch import save

    return canonical_header(save(dict(tensors), metadata=dict(metadata)))
