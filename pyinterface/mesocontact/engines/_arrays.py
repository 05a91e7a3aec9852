"""Small array helpers shared by the reference engine's modules (input checks, row-wise cross)."""

from __future__ import annotations

import numpy as np

from ..law import cross_rows  # the one row-wise cross product (the law needs it too)

__all__ = ["check_array", "cross_rows"]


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
