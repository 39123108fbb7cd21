"""The sensor noise model of SPEC section 3, applied to robot-centred maps.

Random numbers come from each world's own generator, so a world's noise depends only on its
seed and its own history (the same seed gives the same noise, whatever the batch size).
Uniform draws are the generators' raw 64-bit output read as uint16, several times cheaper
than floats.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _uniform_u16(rngs: Sequence[np.random.Generator], counts: Sequence[int]) -> np.ndarray:
    """Concatenated uint16 uniform draws, `counts[i]` from generator i (raw 64-bit output)."""
    parts = [
        g.bit_generator.random_raw((int(k) + 3) // 4).view(np.uint16)[:k]
        for g, k in zip(rngs, counts, strict=True)
    ]
    return np.concatenate(parts) if parts else np.empty(0, np.uint16)


def corrupt_maps(
    maps: np.ndarray,
    rngs: Sequence[np.random.Generator],
    dropout: np.ndarray,
    false_positive: np.ndarray,
) -> np.ndarray:
    """Drop occupied cells and add false ones, in place. maps uint8 [W, R, M, M]; rates [W].

    Dropout draws one number per occupied cell only (they are a small share of the map),
    false positives one per cell; each world draws from its own generator.
    """
    nw = maps.shape[0]
    cells = maps[0].size
    flat = maps.reshape(-1)
    if np.any(dropout > 0):
        hit = np.flatnonzero(flat.view(bool))  # maps hold 0/1: the bool view is exact
        world = hit // cells
        u = _uniform_u16(rngs, np.bincount(world, minlength=nw))
        thr = np.round(np.asarray(dropout) * 65536.0).astype(np.uint32)
        flat[hit[u < thr[world]]] = 0
    if np.any(false_positive > 0):
        u = _uniform_u16(rngs, [cells] * nw).reshape(nw, cells)
        thr = np.round(np.asarray(false_positive) * 65536.0).astype(np.uint32)[:, None]
        maps.reshape(nw, cells)[u < thr] = 1
    return maps
