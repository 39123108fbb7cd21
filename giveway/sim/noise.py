"""The sensor noise model of SPEC section 3, applied to robot-centred maps.

Random numbers come from each world's own generator, so a world's noise depends only on its
seed and its own history (the same seed gives the same noise, whatever the batch size).
Uniform draws are read as uint16 from raw bytes: several times cheaper than floats at
N x 80 x 80 cells a step.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _uniform_u16(rngs: Sequence[np.random.Generator], cells: int) -> np.ndarray:
    """[W, cells] uint16 uniform draws, one block per world generator."""
    raw = b"".join(g.bytes(2 * cells) for g in rngs)
    return np.frombuffer(raw, dtype=np.uint16).reshape(len(rngs), cells)


def corrupt_maps(
    maps: np.ndarray,
    rngs: Sequence[np.random.Generator],
    dropout: np.ndarray,
    false_positive: np.ndarray,
) -> np.ndarray:
    """Drop occupied cells and add false ones, in place. maps uint8 [W, R, M, M]; rates [W]."""
    nw = maps.shape[0]
    cells = maps[0].size
    flat = maps.reshape(nw, cells)
    if np.any(dropout > 0):
        u = _uniform_u16(rngs, cells)
        keep = u >= np.round(dropout * 65536.0).astype(np.uint32)[:, None]
        flat &= keep
    if np.any(false_positive > 0):
        u = _uniform_u16(rngs, cells)
        flat |= u < np.round(false_positive * 65536.0).astype(np.uint32)[:, None]
    return maps
