"""Multi-sensor depth sequences on disk: one ``.npz`` of clouds and fixed sensor poses.

Layout (read with ``allow_pickle=False``):

* ``poses``: (n_sensors, 4, 4) float64, sensor->floor;
* ``clouds``: (n_frames, n_sensors, h, w, 3) float32 organised clouds in each sensor's
  frame, NaN where nothing returned;
* optional ``person_ids``: (n_frames, n_sensors, h, w) int32 (simulated truth, -1 none);
* optional ``truth``: (n_frames, max_people, 4) float64 rows (x, y, height, id), NaN padded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError
from lsn.npz import read_npz


@dataclass(frozen=True)
class DepthSequence:
    """Frames of several fixed depth sensors (see the module docstring for shapes)."""

    poses: np.ndarray
    clouds: np.ndarray
    person_ids: np.ndarray | None = None
    truth: np.ndarray | None = None

    @property
    def n_frames(self) -> int:
        return int(self.clouds.shape[0])

    def frame(self, k: int) -> list[np.ndarray]:
        """Clouds of every sensor in frame ``k``."""
        return list(self.clouds[k])


def save_sequence(path: str | Path, seq: DepthSequence) -> Path:
    """Write ``seq`` to ``path`` (.npz)."""
    path = Path(path)
    arrays = {"poses": seq.poses, "clouds": seq.clouds}
    if seq.person_ids is not None:
        arrays["person_ids"] = seq.person_ids
    if seq.truth is not None:
        arrays["truth"] = seq.truth
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    return path


def load_sequence(path: str | Path) -> DepthSequence:
    """Read a sequence written by :func:`save_sequence`; :class:`DataFileError` if malformed."""
    path = Path(path)
    arrays = read_npz(path, what=".npz sequence")
    for key in ("poses", "clouds"):
        if key not in arrays:
            raise DataFileError(f"{path}: no '{key}' array (has {sorted(arrays)})")
    poses, clouds = arrays["poses"], arrays["clouds"]
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise DataFileError(f"{path}: poses must have shape (n_sensors, 4, 4), got {poses.shape}")
    if clouds.ndim not in (4, 5) or clouds.shape[1] != len(poses) or clouds.shape[-1] != 3:
        raise DataFileError(f"{path}: clouds must have shape (n_frames, {len(poses)}, h, w, 3), got {clouds.shape}")
    return DepthSequence(poses, clouds, arrays.get("person_ids"), arrays.get("truth"))
