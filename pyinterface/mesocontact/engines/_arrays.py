"""Small array helpers shared by the reference engine's modules (input checks, row-wise cross)."""

from __future__ import annotations

import numpy as np

__all__ = ["check_array", "cross_rows"]


def cross_rows(a, b):
    """Row-wise cross product of (M, 3) arrays (np.cross is slow for small M)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[:, 0] = a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1]
    out[:, 1] = a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2]
    out[:, 2] = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    return out


def check_array(name, a, shape=None, positive=False):
    """``a`` as a float array (a copy), checked: shape, all finite, optionally all > 0.

    Raises
    ------
    ValueError
        Naming ``name`` and the rule that failed.
    """
    a = np.array(a, dtype=float)
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name}: shape {a.shape} expected {shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: all entries must be finite")
    if positive and not np.all(a > 0.0):
        raise ValueError(f"{name}: all entries must be > 0")
    return a
