"""Top-down layering: the floor-frame cloud cut into horizontal slices of equal height.

``M = ceil((z_max - z_min) / slice_height)`` layers between the region of interest's
heights; layer ``j`` holds ``z_min + j * SH <= z < z_min + (j + 1) * SH`` (the top bound
``z_max`` itself goes into the last layer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError


@dataclass(frozen=True)
class LayeringConfig:
    """Horizontal slices of the region of interest."""

    slice_height: float = field(0.25, description="height of one layer (m); the paper found 25 cm best")

    def __post_init__(self) -> None:
        if not self.slice_height > 0:
            raise InputError(f"LayeringConfig.slice_height must be > 0, got {self.slice_height}")


def n_layers(z_min: float, z_max: float, slice_height: float) -> int:
    """``M = ceil((z_max - z_min) / slice_height)`` (at least 1)."""
    if not z_max > z_min:
        raise InputError(f"layering: need z_max > z_min, got {z_min}, {z_max}")
    return max(1, math.ceil((z_max - z_min) / slice_height - 1e-9))


def assign_layers(z: np.ndarray, z_min: float, z_max: float, config: LayeringConfig = LayeringConfig()) -> np.ndarray:
    """Layer index of each height.

    Parameters
    ----------
    z : ndarray of shape (n,)
        Heights in the floor frame, inside ``[z_min, z_max]``.

    Returns
    -------
    ndarray of shape (n,) int64
        Values in ``0 .. M-1``.
    """
    m = n_layers(z_min, z_max, config.slice_height)
    layer = np.floor((np.asarray(z, dtype=np.float64) - z_min) * (1.0 / config.slice_height)).astype(np.int64)
    np.clip(layer, 0, m - 1, out=layer)
    return layer
