"""Multi-sensor depth sequences on disk: one ``.npz`` of clouds and fixed sensor poses.

Layout (read with ``allow_pickle=False``):

* ``poses``: (n_sensors, 4, 4) float64, sensor->floor;
* ``clouds``: (n_frames, n_sensors, h, w, 3) float32 organised clouds in each sensor's
  frame, NaN where nothing returned;
* optional ``person_ids``: (n_frames, n_sensors, h, w) int32 (simulated truth, -1 none);
* optional ``truth``: (n_frames, max_people, 4) float64 rows (x, y, height, id), NaN padded.

:func:`load_sequence` also reads the folder that ``lsn simulate --sensor multi`` writes
(:func:`read_sequence_folder`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError
from lsn.io.cloud import read_cloud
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
    """Read a sequence written by :func:`save_sequence` (or a folder, see :func:`read_sequence_folder`).

    Raises :class:`DataFileError` if malformed.
    """
    path = Path(path)
    if path.is_dir():
        return read_sequence_folder(path)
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


def read_sequence_folder(folder: str | Path) -> DepthSequence:
    """Read the folder of a multi-sensor sequence written by ``lsn simulate --sensor multi``.

    The folder holds ``manifest.json`` (per frame, each sensor's cloud file and sensor->world
    pose, and every person's truth) and one organised cloud per frame and sensor, whose
    ``label`` field is the person id. The world frame of the simulator is a floor frame (z up,
    the floor at z = 0), so the poses are sensor->floor.

    Returns
    -------
    DepthSequence
        ``clouds`` (n_frames, n_sensors, h, w, 3) float32, ``person_ids`` (n_frames, n_sensors, h, w)
        int32, ``truth`` (n_frames, max_people, 4) rows x, y, height, id.

    Raises
    ------
    DataFileError
        No manifest, not a multi-sensor sequence, sensors that move or differ in size, or a bad cloud file.
    """

    folder = Path(folder)
    manifest_path = folder / "manifest.json"
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    except FileNotFoundError as exc:
        raise DataFileError(f"{folder}: no manifest.json (not a folder written by `lsn simulate`)") from exc
    except (OSError, ValueError) as exc:
        raise DataFileError(f"{manifest_path}: not readable JSON: {exc}") from exc
    if manifest.get("sensor") != "multi":
        raise DataFileError(
            f"{folder}: a sequence of {manifest.get('sensor')!r} frames; a multi-sensor sequence needs "
            "`lsn simulate --sensor multi`"
        )
    frames = manifest.get("frames") or []
    if not frames:
        raise DataFileError(f"{manifest_path}: no frames")
    poses = np.array([s["pose"] for s in frames[0]["sensors"]], dtype=np.float64)
    clouds, person_ids, truth = [], [], []
    for k, frame in enumerate(frames):
        sensors = frame["sensors"]
        pose_k = np.array([s["pose"] for s in sensors], dtype=np.float64)
        if pose_k.shape != poses.shape or not np.allclose(pose_k, poses):
            raise DataFileError(f"{manifest_path}: the sensors of frame {k} are not those of frame 0 (fixed sensors needed)")
        read = [read_cloud(folder / s["cloud"], organized=True) for s in sensors]
        shapes = {c.points.shape for c in read}
        if len(shapes) != 1 or len(next(iter(shapes))) != 3:
            raise DataFileError(f"{folder}: frame {k}: the sensors' clouds must be organised and of one size, got {shapes}")
        clouds.append(np.stack([c.points for c in read]).astype(np.float32))
        person_ids.append(np.stack([c.labels if c.labels is not None else np.full(c.points.shape[:2], -1)
                                    for c in read]).astype(np.int32))
        truth.append([[p["position"][0], p["position"][1], p["height"], p["person_id"]] for p in frame["people"]])
    rows = max((len(t) for t in truth), default=0)
    truth_arr = np.full((len(frames), rows, 4), np.nan)
    for k, t in enumerate(truth):
        if t:
            truth_arr[k, : len(t)] = t
    if len({c.shape for c in clouds}) != 1:
        raise DataFileError(f"{folder}: the frames' clouds differ in size")
    return DepthSequence(poses, np.stack(clouds), np.stack(person_ids), truth_arr)
