"""Automatic labelling of laser clusters from camera person masks (the paper's contribution, section 4.1).

Every laser point of a cluster is moved into the camera frame by the laser -> camera
extrinsic and projected into the image with the camera intrinsics. A point is *on a
person* when a person-mask pixel within ``window_px`` of its projection has a depth that
agrees with the point's own depth within ``depth_tolerance``, or, searching sideways along
the image row, within ``lateral_tolerance`` metres (people walk: the camera frame and the
scan are not taken at the same instant, hence the tolerances). A cluster
is a leg when at least ``min_fraction`` of its points in the image are on a person,
background otherwise, and unlabelled (-1) when too few of its points fall in the image
(the camera sees less than the laser).

Masks come from a :class:`MaskProvider`: :class:`SimulatorMasks` (the simulator's exact
instance masks and depth) or :class:`MaskRCNNMasks` (torchvision's Mask R-CNN on colour
images, with weights read only from a file the user names; it never downloads).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from lsn.config import field
from lsn.errors import DataFileError, InputError, ModelFileError, OptionalDependencyError
from lsn.geometry import CameraIntrinsics, validate_pose
from lsn.laser.segmentation import Segments


@dataclass(frozen=True)
class LabellingConfig:
    """How masks label clusters."""

    depth_tolerance: float = field(0.25, description="largest |mask depth - laser depth| (m) of a point on a person")
    window_px: int = field(2, description="half-size (px) of the window searched around each projected point")
    lateral_tolerance: float = field(
        0.0, description="also search sideways along the image row up to this distance (m at the point's depth): walking offset"
    )
    min_fraction: float = field(0.5, description="fraction of a cluster's in-image points on a person that makes it a leg")
    min_in_image: float = field(0.5, description="clusters with a smaller fraction of their points in the image stay unlabelled")
    use_depth: bool = field(True, description="check depth agreement (False: the mask alone decides)")

    def __post_init__(self) -> None:
        if self.depth_tolerance <= 0 or self.window_px < 0 or self.lateral_tolerance < 0:
            raise InputError("LabellingConfig: depth_tolerance must be > 0, window_px and lateral_tolerance >= 0")
        if not (0 < self.min_fraction <= 1 and 0 < self.min_in_image <= 1):
            raise InputError("LabellingConfig: min_fraction and min_in_image must lie in (0, 1]")


@dataclass(frozen=True)
class PersonMasks:
    """The people a camera saw in one frame.

    Attributes
    ----------
    labels : ndarray of shape (height, width), int
        Person instance of each pixel, -1 for none.
    depth : ndarray of shape (height, width) or None
        Depth (m, along the optical axis) of each pixel, NaN where unknown; None if the
        camera gives no depth (then only the mask decides).
    """

    labels: np.ndarray
    depth: np.ndarray | None = None


class MaskProvider(Protocol):
    """Anything that gives the person masks of frame ``index``."""

    def __len__(self) -> int: ...

    def person_masks(self, index: int) -> PersonMasks: ...


class SimulatorMasks:
    """The simulator's instance masks and depth images (exact masks: the labeller's best case).

    Parameters
    ----------
    masks : sequence of ndarray of shape (h, w), int
        Person id per pixel, -1 for none.
    depths : sequence of ndarray of shape (h, w)
    """

    def __init__(self, masks: Sequence[np.ndarray], depths: Sequence[np.ndarray] | None) -> None:
        if depths is not None and len(depths) != len(masks):
            raise InputError(f"SimulatorMasks: {len(masks)} masks but {len(depths)} depth images")
        self.masks = masks
        self.depths = depths

    def __len__(self) -> int:
        return len(self.masks)

    def person_masks(self, index: int) -> PersonMasks:
        return PersonMasks(np.asarray(self.masks[index]), None if self.depths is None else np.asarray(self.depths[index]))


class MaskRCNNMasks:
    """Person masks from torchvision's Mask R-CNN (ResNet-50 FPN) on colour images.

    The weights are read ONLY from ``weights_path`` (a ``state_dict`` saved with
    ``torch.save``, loaded with ``weights_only=True``); nothing is ever downloaded.

    Parameters
    ----------
    weights_path : str or Path
        The COCO-trained ``maskrcnn_resnet50_fpn`` weights on disk.
    images : sequence of ndarray of shape (h, w, 3), uint8
        Colour images, RGB.
    depths : sequence of ndarray of shape (h, w), optional
        Registered depth images (m), for the depth check.
    score_threshold, mask_threshold : float
        Detections (COCO class 1, person) scoring less are ignored; mask pixels above
        ``mask_threshold`` belong to the person.

    Raises
    ------
    DataFileError
        ``weights_path`` does not exist.
    OptionalDependencyError
        torch or torchvision is not installed.
    ModelFileError
        The file does not hold Mask R-CNN weights.
    """

    def __init__(
        self,
        weights_path: str | Path,
        images: Sequence[np.ndarray],
        depths: Sequence[np.ndarray] | None = None,
        score_threshold: float = 0.7,
        mask_threshold: float = 0.5,
    ) -> None:
        path = Path(weights_path)
        if not path.is_file():
            raise DataFileError(f"{path}: no such Mask R-CNN weights file (lsn never downloads weights; give a local file)")
        try:
            import torch
            from torchvision.models.detection import maskrcnn_resnet50_fpn
        except ImportError as exc:
            raise OptionalDependencyError(
                "the Mask R-CNN mask provider needs torch and torchvision (pip install torch torchvision)"
            ) from exc
        model = maskrcnn_resnet50_fpn(weights=None, weights_backbone=None)
        try:
            state = torch.load(path, map_location="cpu", weights_only=True)
            model.load_state_dict(state)
        except Exception as exc:  # torch raises many types for a wrong or corrupt file
            raise ModelFileError(f"{path}: not Mask R-CNN ResNet-50 FPN weights ({type(exc).__name__}: {exc})") from exc
        model.eval()
        self._torch = torch
        self.model = model
        self.images = images
        self.depths = depths
        self.score_threshold = score_threshold
        self.mask_threshold = mask_threshold

    def __len__(self) -> int:
        return len(self.images)

    def person_masks(self, index: int) -> PersonMasks:
        torch = self._torch
        img = np.asarray(self.images[index])
        if img.ndim != 3 or img.shape[2] != 3:
            raise InputError(f"MaskRCNNMasks: image {index} has shape {img.shape}, expected (h, w, 3)")
        x = torch.from_numpy(np.ascontiguousarray(img)).permute(2, 0, 1).float() / 255.0
        with torch.no_grad():
            out = self.model([x])[0]
        keep = (out["labels"] == 1) & (out["scores"] >= self.score_threshold)
        masks = (out["masks"][keep, 0] >= self.mask_threshold).numpy()
        labels = np.full(img.shape[:2], -1, dtype=np.int64)
        for i in np.argsort(out["scores"][keep].numpy()):  # best detection painted last
            labels[masks[i]] = i
        depth = None if self.depths is None else np.asarray(self.depths[index])
        return PersonMasks(labels, depth)


def project(points_xy: np.ndarray, laser_to_camera: np.ndarray, camera: CameraIntrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates and optical depth of laser points.

    Parameters
    ----------
    points_xy : ndarray of shape (n, 2)
        Points in the laser frame (its scan plane, z = 0).
    laser_to_camera : ndarray of shape (4, 4)
    camera : CameraIntrinsics

    Returns
    -------
    uv : ndarray of shape (n, 2)
        Pixel column, row (NaN behind the camera).
    z : ndarray of shape (n,)
        Depth along the optical axis (m).
    """
    T = validate_pose(laser_to_camera, "laser_to_camera")
    p = points_xy @ T[:3, :2].T + T[:3, 3]
    u, v, z = camera.project(p)
    return np.column_stack([u, v]), z


def label_clusters(
    seg: Segments,
    masks: MaskProvider,
    laser_to_camera: np.ndarray,
    camera: CameraIntrinsics,
    config: LabellingConfig,
) -> np.ndarray:
    """Leg (1) / background (0) / unlabelled (-1) for every cluster, from the masks of its scan.

    Parameters
    ----------
    seg : Segments
        Clusters of ``seg.n_scans`` scans; scan ``s`` is labelled by ``masks.person_masks(s)``.
    masks : MaskProvider
    laser_to_camera : ndarray of shape (4, 4)
    camera : CameraIntrinsics
    config : LabellingConfig

    Returns
    -------
    ndarray of shape (n_clusters,), int
    """
    if len(masks) < seg.n_scans:
        raise InputError(f"label_clusters: {seg.n_scans} scans but only {len(masks)} mask frames")
    labels = np.full(seg.n_clusters, -1, dtype=np.int64)
    if seg.n_clusters == 0:
        return labels
    uv, z = project(seg.points, laser_to_camera, camera)
    ui = np.round(uv[:, 0])
    vi = np.round(uv[:, 1])
    inside = np.isfinite(ui) & (ui >= 0) & (ui < camera.width) & (vi >= 0) & (vi < camera.height)
    ui = np.where(inside, ui, 0).astype(np.int64)
    vi = np.where(inside, vi, 0).astype(np.int64)
    point_scan = seg.scan[seg.cluster]
    on_person = np.zeros(seg.points.shape[0], dtype=bool)
    w = config.window_px
    offs = [(du, dv) for du in range(-w, w + 1) for dv in range(-w, w + 1)]
    for s in np.unique(point_scan[inside]):
        pm = masks.person_masks(int(s))
        lab = np.asarray(pm.labels)
        if lab.shape != (camera.height, camera.width):
            raise InputError(f"mask of frame {s} has shape {lab.shape}, the camera model {(camera.height, camera.width)}")
        idx = np.flatnonzero(inside & (point_scan == s))
        hit = np.zeros(idx.size, dtype=bool)
        reach = np.maximum(w, np.ceil(camera.fx * config.lateral_tolerance / np.maximum(z[idx], 1e-3))).astype(np.int64)
        wide = [(du, 0) for du in range(-int(reach.max()), int(reach.max()) + 1) if abs(du) > w] if reach.max() > w else []
        for du, dv in offs + wide:
            if abs(du) > w and not np.any(reach >= abs(du)):
                continue
            uu = np.clip(ui[idx] + du, 0, camera.width - 1)
            vv = np.clip(vi[idx] + dv, 0, camera.height - 1)
            ok = lab[vv, uu] >= 0
            if config.use_depth and pm.depth is not None:
                d = np.asarray(pm.depth)[vv, uu]
                with np.errstate(invalid="ignore"):
                    ok &= np.abs(d - z[idx]) <= config.depth_tolerance
            if abs(du) > w:
                ok &= reach >= abs(du)
            hit |= ok
        on_person[idx] = hit
    n_in = np.add.reduceat(inside.astype(np.float64), seg.start)
    n_on = np.add.reduceat(on_person.astype(np.float64), seg.start)
    labelled = n_in >= config.min_in_image * seg.count
    frac = np.where(n_in > 0, n_on / np.maximum(n_in, 1.0), 0.0)
    labels[labelled] = (frac[labelled] >= config.min_fraction).astype(np.int64)
    return labels


def agreement(auto: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """How automatic labels compare with the truth, over the clusters the labeller labelled.

    Returns counts (tp, fp, fn, tn, unlabelled, unlabelled_legs) and agreement, precision,
    recall and Cohen's kappa of the leg label.
    """
    auto = np.asarray(auto)
    truth = np.asarray(truth)
    if auto.shape != truth.shape:
        raise InputError(f"agreement: {auto.shape} labels vs {truth.shape} truths")
    m = auto >= 0
    a, t = auto[m] == 1, truth[m] == 1
    tp, fp = int(np.sum(a & t)), int(np.sum(a & ~t))
    fn, tn = int(np.sum(~a & t)), int(np.sum(~a & ~t))
    n = max(tp + fp + fn + tn, 1)
    po = (tp + tn) / n
    pe = ((tp + fp) * (tp + fn) + (fn + tn) * (fp + tn)) / (n * n)
    return {
        "labelled": int(m.sum()), "unlabelled": int((~m).sum()), "unlabelled_legs": int(np.sum(~m & (truth == 1))),
        "tp": tp, "fp": fp, "fn": fn, "tn": tn,
        "agreement": po,
        "precision": tp / (tp + fp) if tp + fp else float("nan"),
        "recall": tp / (tp + fn) if tp + fn else float("nan"),
        "kappa": (po - pe) / (1 - pe) if pe < 1 else float("nan"),
    }
