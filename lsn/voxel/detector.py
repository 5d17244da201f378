"""The voxel-space CNN people detector (Dybedal et al.): merge -> cluster -> flatten -> classify.

A person is reported when both flattened views of a candidate cluster are
classified 'Human'; its position is the centre of the cluster's box, and the box
is reported with it (section 2.4 of the paper).

Each sensor's cloud may be a numpy array, an Open3D (legacy or tensor) cloud or a rosbags
``sensor_msgs/msg/PointCloud2`` message (:func:`lsn.io.inputs.as_points`). The detections are
in the floor (world) frame of the sensor poses.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator

from lsn.config import field, from_dict, to_dict
from lsn.errors import ConfigError, InputError, ModelFileError, NotFittedError
from lsn.io.detections import DECIMALS, person_json, vector_json
from lsn.io.inputs import as_points
from lsn.voxel.clustering import Cluster, ClusterConfig, candidate_mask, cluster_voxels
from lsn.voxel.cnn import VoxelImageClassifier, model_paths, torch_threads
from lsn.voxel.flatten import flatten_cluster
from lsn.voxel.merge import MergeConfig, VoxelCloud, merge_clouds
from lsn.voxel_grid import CleanTable

DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "models" / "voxel_default.npz"
MAX_GRID_CELLS = 64_000_000  # voxels of the grid over the volume of interest (the default: 3.9 million)


@dataclass(frozen=True)
class VoxelDetectorConfig:
    """The voxel CNN detector: merging, segmentation and the decision rule."""

    merge: MergeConfig = field(default_factory=MergeConfig, description="voxel grid and volume of interest")
    cluster: ClusterConfig = field(default_factory=ClusterConfig, description="segmentation and candidate gates")
    threshold: float = field(0.5, description="a view is 'Human' when its Human probability is at least this")
    require_both_views: bool = field(True, description="a person needs both views 'Human' (the paper); else either")
    background_dilation: int = field(
        1, description="voxels by which the static background of fit_background is grown before it is removed"
    )
    threads: int = field(
        1, description="torch CPU threads of the classify stage, set around it and restored (0: the caller's torch "
        "setting); 1 measured 36 merged frames/s against 3.9 with torch's own 2 threads on a 2-core machine"
    )

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise ConfigError(f"threshold must be in [0, 1], got {self.threshold}")
        if self.threads < 0:
            raise ConfigError(f"threads must be >= 0, got {self.threads}")
        # the dense arrays a frame may need (the background grid, a candidate's box), within bounds
        cells = math.prod(self.merge.grid_shape)
        box = (self.cluster.max_width / self.merge.voxel_size) ** 2 * (self.cluster.max_height / self.merge.voxel_size)
        if cells > MAX_GRID_CELLS or not box <= MAX_GRID_CELLS:
            raise ConfigError(
                f"the voxel grid ({self.merge.grid_shape} voxels of {self.merge.voxel_size:g} m) or a candidate's box "
                f"({self.cluster.max_width:g} x {self.cluster.max_width:g} x {self.cluster.max_height:g} m) has more than "
                f"{MAX_GRID_CELLS:,} voxels"
            )


@dataclass(frozen=True)
class VoxelDetection:
    """One detected person (floor frame).

    Attributes
    ----------
    position : ndarray of shape (3,)
        Centre of the cluster's box.
    box_min, box_max : ndarray of shape (3,)
    score : float
        The smaller of the two views' Human probabilities.
    scores : tuple of float
        Human probability of the xz and the yz view.
    n_voxels : int
    """

    position: np.ndarray
    box_min: np.ndarray
    box_max: np.ndarray
    score: float
    scores: tuple[float, float]
    n_voxels: int

    @property
    def height(self) -> float:
        """Top of the box above the floor (m): the measured height of a standing person."""
        return float(self.box_max[2])

    def to_json(self) -> dict[str, Any]:
        """The person in the common JSON form (:func:`lsn.io.detections.person_json`).

        The position is already in the floor (world) frame of the sensor poses, so
        ``floor_position`` equals ``position``. Extras: ``box_min``, ``box_max``, ``height``,
        ``scores`` (the xz and yz views' Human probabilities) and ``n_voxels``.
        """
        return person_json(
            self.position, self.position, self.score,
            box_min=vector_json(self.box_min), box_max=vector_json(self.box_max),
            height=round(self.height, DECIMALS), scores=[round(float(s), DECIMALS) for s in self.scores],
            n_voxels=int(self.n_voxels),
        )


@dataclass
class FrameAnalysis:
    """Everything the detector computed on one frame (for evaluation and benchmarks).

    Attributes
    ----------
    cloud : VoxelCloud
    clusters : list of Cluster
        Every cluster before gating.
    candidates : list of int
        Indices into ``clusters`` of those that passed the gates.
    scores : ndarray of shape (n_candidates, 2)
        Human probability of each candidate's xz and yz view.
    detections : list of VoxelDetection
    detected : list of int
        Index into ``clusters`` of each detection.
    seconds : dict of str to float
        Wall-clock time of each stage: merge, cluster, flatten, classify.
    cpu_seconds : dict of str to float
        Process CPU time of each stage (on a shared machine it grows much less with the load than the wall clock).
    """

    cloud: VoxelCloud
    clusters: list[Cluster]
    candidates: list[int]
    scores: np.ndarray
    detections: list[VoxelDetection]
    detected: list[int]
    seconds: dict[str, float]
    cpu_seconds: dict[str, float]


class VoxelCnnDetector(BaseEstimator):
    """People in merged multi-sensor depth data, by flattened clusters and a CNN (a scikit-learn estimator).

    Parameters
    ----------
    config : VoxelDetectorConfig
    classifier : VoxelImageClassifier, optional
        The classifier :meth:`fit` trains a copy of (default: the ``native`` preset); a fitted one
        with ``warm_start`` goes on training. A detector around an already fitted classifier:
        :meth:`from_classifier`.

    Attributes
    ----------
    classifier_ : VoxelImageClassifier
        The fitted classifier (after ``fit``, ``load`` or ``from_classifier``).
    background_ : ndarray of shape (nx, ny, nz), bool, or None
        Static voxels removed before clustering (after :meth:`fit_background`; not part of the paper's
        method, and not saved with the model: it belongs to one installation of the sensors).

    Notes
    -----
    A detector keeps a scratch lookup table of the clustering between frames (filling a fresh one
    would cost several ms a frame), so one instance must not analyse two frames at once from two
    threads: give each thread its own detector.
    """

    def __init__(
        self, config: VoxelDetectorConfig = VoxelDetectorConfig(), classifier: VoxelImageClassifier | None = None
    ) -> None:
        self.config = config
        self.classifier = classifier

    def __sklearn_is_fitted__(self) -> bool:
        return "classifier_" in vars(self)

    def _use(self, classifier: VoxelImageClassifier) -> VoxelCnnDetector:
        """Make ``classifier`` (fitted) the detector's, with a fresh scratch lookup table of the clustering."""
        self.classifier_ = classifier
        self._cell_table = CleanTable()  # reused between frames
        return self

    @classmethod
    def from_classifier(
        cls, classifier: VoxelImageClassifier, config: VoxelDetectorConfig = VoxelDetectorConfig()
    ) -> VoxelCnnDetector:
        """A fitted detector around an already fitted (loaded, fine-tuned) ``classifier``."""
        if "network_" not in vars(classifier):
            raise NotFittedError("VoxelCnnDetector.from_classifier: the classifier is not fitted")
        return cls(config, classifier)._use(classifier)

    def fit_background(self, frames: Sequence[tuple[Sequence[Any], Sequence[np.ndarray]]]) -> VoxelCnnDetector:
        """Learn the static background from frames of the empty scene: ``[(clouds, poses), ...]``; returns self.

        Every voxel occupied in any of them, grown by ``background_dilation`` voxels, is
        removed from later frames before clustering, so people next to machines or shelves
        are no longer merged with them, and static structures are never candidates.
        """
        from scipy import ndimage

        cfg = self.config
        occupied = np.zeros(cfg.merge.grid_shape, dtype=bool)
        flat = occupied.reshape(-1)
        for clouds, poses in frames:
            flat[merge_clouds(_sensor_points(clouds), poses, cfg.merge).keys] = True
        if cfg.background_dilation > 0:
            occupied = ndimage.binary_dilation(occupied, np.ones((3, 3, 3), dtype=bool),
                                               iterations=cfg.background_dilation)
        self.background_ = occupied
        return self

    def _remove_background(self, cloud: VoxelCloud) -> VoxelCloud:
        bg = vars(self).get("background_")
        if bg is None:
            return cloud
        if bg.shape != cloud.shape:
            raise InputError(f"background grid {bg.shape} does not match the cloud's grid {cloud.shape}")
        moving = ~bg.ravel()[cloud.keys]
        return VoxelCloud(cloud.keys[moving], cloud.values[moving], cloud.shape, cloud.origin, cloud.voxel_size)

    def fit(
        self,
        images: Sequence[np.ndarray],
        labels: Sequence[int] | np.ndarray,
        validation: tuple[Sequence[np.ndarray], Sequence[int] | np.ndarray] | None = None,
    ) -> VoxelCnnDetector:
        """Train a copy of ``classifier`` on flattened images (1 = Human); returns self."""
        clf = copy.deepcopy(self.classifier) if self.classifier is not None else VoxelImageClassifier()
        return self._use(clf.fit(images, labels, validation=validation))

    def _check_fitted(self) -> VoxelImageClassifier:
        if "classifier_" not in vars(self):
            raise NotFittedError("VoxelCnnDetector is not fitted: call fit(), load(), default() or from_classifier() first")
        return self.classifier_

    def analyse(self, clouds: Sequence[Any], poses: Sequence[np.ndarray]) -> FrameAnalysis:
        """Run every stage on one frame of several sensors (see :meth:`detect`), keeping the intermediates."""
        self._check_fitted()
        c0, t0 = time.process_time(), time.perf_counter()
        cloud = merge_clouds(_sensor_points(clouds), poses, self.config.merge)
        return self.analyse_cloud(cloud, merge_seconds=time.perf_counter() - t0,
                                  merge_cpu_seconds=time.process_time() - c0)

    def analyse_cloud(self, cloud: VoxelCloud, merge_seconds: float = 0.0,
                      merge_cpu_seconds: float = 0.0) -> FrameAnalysis:
        """Cluster, flatten and classify an already merged ``cloud`` (``merge_*``: the times to report for merging)."""
        clf = self._check_fitted()
        cfg = self.config
        c0, t0 = time.process_time(), time.perf_counter()
        cloud = self._remove_background(cloud)
        clusters = cluster_voxels(cloud, cfg.cluster, self._cell_table)
        candidates = [int(i) for i in np.flatnonzero(candidate_mask(clusters, cfg.cluster))]
        c1, t1 = time.process_time(), time.perf_counter()
        images: list[np.ndarray] = []
        for i in candidates:
            images.extend(flatten_cluster(clusters[i]))
        c2, t2 = time.process_time(), time.perf_counter()
        with torch_threads(cfg.threads if images else 0):
            scores = clf.predict_proba(images)[:, 1].reshape(-1, 2) if images else np.zeros((0, 2))
        c3, t3 = time.process_time(), time.perf_counter()
        detections, detected = [], []
        for i, (s_xz, s_yz) in zip(candidates, scores):
            ok = (min(s_xz, s_yz) if cfg.require_both_views else max(s_xz, s_yz)) >= cfg.threshold
            if ok:
                c = clusters[i]
                detections.append(
                    VoxelDetection(c.center, c.box_min, c.box_max, float(min(s_xz, s_yz)),
                                   (float(s_xz), float(s_yz)), c.n_voxels)
                )
                detected.append(i)
        seconds = {"merge": merge_seconds, "cluster": t1 - t0, "flatten": t2 - t1, "classify": t3 - t2}
        cpu = {"merge": merge_cpu_seconds, "cluster": c1 - c0, "flatten": c2 - c1, "classify": c3 - c2}
        return FrameAnalysis(cloud, clusters, candidates, scores, detections, detected, seconds, cpu)

    def detect(self, clouds: Sequence[Any], poses: Sequence[np.ndarray]) -> list[VoxelDetection]:
        """People in one frame.

        Parameters
        ----------
        clouds : sequence of arrays of shape (n_i, 3) or (h, w, 3), Open3D clouds or PointCloud2 messages
            Each sensor's points in its own frame; NaN where nothing returned (see :func:`lsn.io.inputs.as_points`).
        poses : sequence of arrays of shape (4, 4)
            Sensor->floor poses.

        Returns
        -------
        list of VoxelDetection
        """
        return self.analyse(clouds, poses).detections

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> Path:
        """Write the classifier (``.npz`` + ``.json``) with this detector's config; returns the .npz path."""
        clf = self._check_fitted()
        return clf.save(path, extra={"detector_config": to_dict(self.config)})

    @classmethod
    def load(cls, path: str | Path) -> VoxelCnnDetector:
        """A detector from a model written by :meth:`save` or ``lsn train voxel-images``."""
        clf = VoxelImageClassifier.load(path)
        extra = clf.metadata_.get("extra", {})
        cfg_data = extra.get("detector_config") if isinstance(extra, dict) else None
        try:
            config = from_dict(VoxelDetectorConfig, cfg_data) if cfg_data is not None else VoxelDetectorConfig()
        except (ConfigError, InputError) as exc:
            raise ModelFileError(f"{model_paths(path)[1]}: bad detector configuration: {exc}") from exc
        return cls.from_classifier(clf, config)

    @classmethod
    def default(cls, config: VoxelDetectorConfig | None = None) -> VoxelCnnDetector:
        """The detector with the model shipped in ``lsn/models/voxel_default`` (``config`` replaces its config)."""
        det = cls.load(DEFAULT_MODEL)
        return det if config is None else det.set_params(config=config)


def _sensor_points(clouds: Sequence[Any]) -> list[np.ndarray]:
    """Each sensor's cloud as a numpy array (:func:`lsn.io.inputs.as_points`)."""
    return [as_points(c, f"clouds[{i}]") for i, c in enumerate(clouds)]
