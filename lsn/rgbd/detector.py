"""People in RGB-D point clouds from histograms of local surface normals (the LSN paper).

:class:`SurfaceNormalDetector` builds its stages once and runs them in order::

    pose -> ROI -> voxel grid -> normals (whole cloud) -> layers -> clusters per layer
         -> features -> random forest -> bottom-up assembly -> detections

Clouds arrive in the sensor frame (camera: x right, y down, z forward), organised
(h, w, 3) or not (n, 3), NaN where nothing was seen: a numpy array, an Open3D (legacy or
tensor) cloud or a rosbags ``sensor_msgs/msg/PointCloud2`` message (:func:`lsn.io.inputs.as_points`).
The work is done in the floor frame (x forward, y left, z up, floor at 0); every
:class:`Detection` is reported in the caller's (sensor) frame, with its floor-frame position
and its height above the floor.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator

from lsn.background import StaticBackground
from lsn.config import from_dict, to_dict
from lsn.errors import ConfigError, InputError, ModelFileError, NoFloorError, NotFittedError
from lsn.geometry import invert_pose, transform_points, validate_pose
from lsn.io.detections import DECIMALS, person_json, vector_json
from lsn.io.frames import RGBDFrame  # the labelled frame fit trains on (re-exported by lsn.rgbd)
from lsn.io.inputs import as_points
from lsn.rgbd.assembly import assemble, hidden_sides
from lsn.rgbd.clustering import cluster_layers
from lsn.rgbd.config import FEATURE_SECTIONS, INTERCHANGEABLE, DecisionConfig, SurfaceNormalConfig
from lsn.rgbd.features import cluster_shapes, feature_names
from lsn.rgbd.floor import FloorTracker, estimate_floor, pose_from_plane, sensor_axes
from lsn.rgbd.forest import ForestClassifier, TreeEnsemble, load_model, save_model
from lsn.rgbd.layering import assign_layers
from lsn.rgbd.normals import estimate_normals
from lsn.rgbd.roi import crop
from lsn.rgbd.sorting import stable_argsort
from lsn.voxel_grid import NeighbourPairs, VoxelGrid, Voxels

log = logging.getLogger(__name__)

DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "models" / "rgbd_default.npz"
DEFAULT_CONFIG = SurfaceNormalConfig()  # the paper's parameters with lsn's defaults (lsn.rgbd.config)
MIN_POINTS = 10  # a cloud with fewer finite points is refused (InputError), not searched
STAGES: tuple[str, ...] = ("pose", "roi", "voxel", "pairs", "layers", "clusters", "normals", "features", "forest", "assembly")


@dataclass(frozen=True)
class Detection:
    """One person.

    Attributes
    ----------
    position : ndarray of shape (3,)
        Centroid of the person's points, caller's frame.
    box_min, box_max : ndarray of shape (3,)
        Axis-aligned box of the person's points in the caller's frame.
    height : float
        Highest point above the floor (m).
    score : float
        Mean forest probability of the person's clusters.
    n_clusters : int
    floor_position : ndarray of shape (3,)
        Centroid in the floor frame (z up, floor at 0).
    clusters : list of ndarray of shape (k_i, 3), optional
        The person's clusters (voxel centroids, caller's frame), bottom layer first.
    points : ndarray of shape (k, 3), optional
        All of the person's input points inside the region of interest, caller's frame.
    cluster_ids : ndarray of int, optional
        The person's clusters in the frame's :class:`Segmentation` (with ``return_clusters``).
    """

    position: np.ndarray
    box_min: np.ndarray
    box_max: np.ndarray
    height: float
    score: float
    n_clusters: int
    floor_position: np.ndarray
    clusters: list[np.ndarray] | None = None
    points: np.ndarray | None = None
    cluster_ids: np.ndarray | None = None

    def to_json(self) -> dict[str, Any]:
        """The person in the common JSON form (:func:`lsn.io.detections.person_json`).

        Extras: ``box_min``, ``box_max`` (caller's frame), ``height`` and ``n_clusters``.
        """
        return person_json(
            self.position, self.floor_position, self.score,
            box_min=vector_json(self.box_min), box_max=vector_json(self.box_max),
            height=round(float(self.height), DECIMALS), n_clusters=int(self.n_clusters),
        )


@dataclass
class Segmentation:
    """What the stages made of one frame (floor frame), before the classifier.

    Attributes
    ----------
    pose : ndarray of shape (4, 4)
    kept : ndarray of shape (k, 3)
        ROI points, floor frame.
    index : ndarray of shape (k,)
        Row of each kept point in the flattened input cloud.
    voxels : Voxels
        Of the kept points (``voxels.inverse`` has shape (k,)).
    normals : ndarray of shape (m, 3)
    layers : ndarray of shape (m,)
        Layer of each voxel.
    labels : ndarray of shape (m,)
        Cluster of each voxel, -1 for none.
    n_clusters : int
    features : ndarray of shape (n_clusters, n_features)
    centres : ndarray of shape (n_clusters, 3)
    cluster_layers : ndarray of shape (n_clusters,)
    points : ndarray of shape (n, 3)
        The input cloud's points (sensor frame) that ``index`` refers to.
    cut : ndarray of shape (n_clusters,) bool
        The clusters that are parts of a too-wide cluster cut between bodies seen from above
        (:func:`lsn.rgbd.clustering.split_wide`).
    """

    pose: np.ndarray
    kept: np.ndarray
    index: np.ndarray
    voxels: Voxels
    normals: np.ndarray
    layers: np.ndarray
    labels: np.ndarray
    n_clusters: int
    features: np.ndarray
    centres: np.ndarray
    cluster_layers: np.ndarray
    points: np.ndarray
    cut: np.ndarray


class SurfaceNormalDetector(BaseEstimator):
    """The RGB-D local-surface-normal people detector (a scikit-learn estimator: ``get_params``, ``clone``).

    Parameters
    ----------
    config : SurfaceNormalConfig

    Attributes
    ----------
    classifier_ : ForestClassifier
        Set by :meth:`fit` or :meth:`load`, its compiled trees built then.
    feature_names_ : list of str
    training_ : dict
        Sample counts of the training run (saved with the model).
    timings_ : dict of str to float
        Milliseconds (wall clock) per stage of the last :meth:`detect` call.
    cpu_timings_ : dict of str to float
        Milliseconds of process CPU time per stage of the last :meth:`detect` call.
    last_pose_ : ndarray of shape (4, 4)
        Sensor-to-floor pose used by the last :meth:`detect` call.

    Notes
    -----
    One instance serves one thread at a time (it reuses lookup tables and, with
    ``config.input.threads > 1``, its own worker thread between frames); give each thread its
    own detector.
    """

    def __init__(self, config: SurfaceNormalConfig = DEFAULT_CONFIG) -> None:
        self.config = config

    def __sklearn_is_fitted__(self) -> bool:
        return "classifier_" in vars(self)

    # ------------------------------------------------------------------ helpers
    def _voxel_grid(self) -> VoxelGrid:
        """The voxel grid of ``config.voxel``, kept with its lookup tables between frames."""
        grid = vars(self).get("_grid")
        if grid is None or grid.config != self.config.voxel:
            grid = self._grid = VoxelGrid(self.config.voxel)
        return grid

    def _as_cloud(self, cloud: Any, flat: bool = True) -> np.ndarray:
        """The cloud as (n, 3) floats (``flat=False``: an organised one stays (h, w, 3)), every ``pixel_stride``-th
        pixel."""
        arr = as_points(cloud)
        shape = arr.shape
        if not np.issubdtype(arr.dtype, np.floating):
            raise InputError(f"cloud must hold floating-point metres, got dtype {arr.dtype}")
        if arr.ndim == 3 and arr.shape[2] == 3:
            s = self.config.input.pixel_stride
            if s > 1:
                arr = arr[::s, ::s]
            self._check_resolution(arr)
            if not flat:
                return arr if arr.dtype == np.float32 else np.asarray(arr, dtype=np.float64)
            arr = arr.reshape(-1, 3)
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise InputError(f"cloud must have shape (n, 3) or (h, w, 3), got {shape}")
        return arr if arr.dtype == np.float32 else np.asarray(arr, dtype=np.float64)  # the ROI reads float32 as it is

    def _check_resolution(self, arr: np.ndarray) -> None:
        """Warn, once per cloud shape, when an organised cloud's pixels are much coarser than those of the frames the
        model learnt from (``training_["pixel_deg_max"]``; a model without it, as the shipped one: 640x480 Kinect v1 /
        Xtion frames, about 0.1 deg a pixel, times ``pixel_stride``). An unfitted detector (in training) says nothing."""
        if "classifier_" not in vars(self):
            return
        seen = vars(self).setdefault("_resolutions_seen", set())
        if arr.shape in seen:
            return
        seen.add(arr.shape)
        step = pixel_step_deg(arr)
        info = vars(self).get("training_") or {}  # (a forest set by hand has no training record)
        trained = float(info.get("pixel_deg_max", TRAINED_PIXEL_DEG * self.config.input.pixel_stride))
        if step is not None and is_coarse(step, trained):
            log.warning("this %dx%d cloud has %.2f deg a pixel, %.1f times the %.2f deg of the frames the model learnt "
                        "from: expect more false people (results/rgbd_empty_robustness: the shipped model, trained at "
                        "640x480, gives 0.6-2 a frame on a real office at 320x240 and 213x160); a model trained at this "
                        "resolution fits it (lsn train rgbd --training with TrainingConfig.sensors)",
                        arr.shape[1], arr.shape[0], step, step / trained, trained)

    def _pool(self) -> ThreadPoolExecutor | None:
        """The detector's worker thread (``config.input.threads`` - 1 of them), made on first use."""
        if self.config.input.threads < 2:
            return None
        if vars(self).get("_executor") is None:
            self._executor = ThreadPoolExecutor(self.config.input.threads - 1, thread_name_prefix="lsn-rgbd")
        return self._executor

    def _check_units(self, p: np.ndarray) -> None:
        """Refuse a cloud of fewer than :data:`MIN_POINTS` finite points, or one not in metres (a sample of 4096 points)."""
        step = max(1, len(p) // 4096)
        x, y, z = np.array(p[::step].T)  # the sample's coordinates, each contiguous
        with np.errstate(invalid="ignore", over="ignore"):
            finite = np.isfinite(x + y + z)
            # the largest |coordinate| of each finite sample point (column maxima: no axis-1 reduction)
            sample = np.abs(x[finite])
            np.maximum(sample, np.abs(y[finite]), out=sample)
            np.maximum(sample, np.abs(z[finite]), out=sample)
            if len(sample) < MIN_POINTS:  # few in the sample: count them all
                n = int(np.count_nonzero(np.isfinite(p[:, 0] + p[:, 1] + p[:, 2])))
                if n < MIN_POINTS:
                    what = "no finite point (empty, or all NaN / inf)" if n == 0 else f"only {n} finite point(s)"
                    raise InputError(
                        f"the cloud has {what}: no people and no floor to find in it (need at least {MIN_POINTS})"
                    )
        if len(sample) and np.median(sample) > self.config.input.max_coordinate:
            raise InputError(
                f"cloud coordinates are around {np.median(sample):.0f}: "
                "expected metres (is it in millimetres? divide by 1000)"
            )

    def resolve_pose(
        self,
        cloud: np.ndarray,
        *,
        pose: np.ndarray | None = None,
        floor_plane: np.ndarray | Sequence[float] | None = None,
        auto_floor: bool = False,
        floor_tracker: FloorTracker | None = None,
    ) -> np.ndarray:
        """The sensor-to-floor pose from exactly one of ``pose``, ``floor_plane``, ``auto_floor``, ``floor_tracker``."""
        given = sum([pose is not None, floor_plane is not None, bool(auto_floor), floor_tracker is not None])
        if given != 1:
            raise InputError(
                "give exactly one of pose=, floor_plane=, auto_floor=True or floor_tracker= (the sensor pose is needed)"
            )
        if pose is not None:
            return validate_pose(pose, "pose")
        arr = self._as_cloud(cloud, flat=False)  # an organised cloud's image says where down and forward are
        if floor_plane is not None:
            return pose_from_plane(floor_plane, sensor_axes(arr, self.config.floor).forward)
        p = arr.reshape(-1, 3)
        self._check_units(p)  # a cloud in millimetres is that, not "no floor found"
        if floor_tracker is not None:
            plane = floor_tracker.update(arr)
            return pose_from_plane(plane, floor_tracker.forward_)
        fc = sensor_axes(arr, self.config.floor)
        return pose_from_plane(estimate_floor(p, fc), fc.forward)

    def prime_background(
        self,
        background: StaticBackground,
        clouds: Iterable[np.ndarray],
        *,
        pose: np.ndarray | None = None,
        floor_plane: np.ndarray | Sequence[float] | None = None,
        auto_floor: bool = False,
    ) -> StaticBackground:
        """Show ``background`` the first ``background.config.min_frames`` of ``clouds`` (a recording's first frames) before
        they are detected, so that they are judged as its later frames are; returns ``background``.

        A recording read from a file can look ahead: without this a fixed camera's static clutter (a monitor, a
        PC tower) is a false person in each of its first ``min_frames`` frames, the frames the model needs to
        learn what never moved. Someone who stands still through all of those frames is then static in them
        too, as they would be from frame ``min_frames`` on anyway. The sensor pose is ``pose``, or the plane
        ``floor_plane``, or with ``auto_floor`` the floor of a :meth:`floor_tracker` of its own over these frames;
        a frame without a floor is left out.
        """
        tracker = self.floor_tracker() if auto_floor else None
        for k, cloud in enumerate(clouds):
            if k >= background.config.min_frames:
                break
            try:
                frame_pose = self.resolve_pose(cloud, pose=pose, floor_plane=floor_plane, floor_tracker=tracker)
            except NoFloorError:
                continue
            background.update(as_points(cloud), frame_pose)
        return background

    def floor_tracker(self) -> FloorTracker:
        """A new :class:`~lsn.rgbd.floor.FloorTracker` with this detector's floor settings, for ``detect(..., floor_tracker=)``."""
        return FloorTracker(self.config.floor)

    def segment(
        self,
        cloud: Any,
        pose: np.ndarray,
        *,
        timings: dict[str, float] | None = None,
        cpu_timings: dict[str, float] | None = None,
    ) -> Segmentation:
        """Run the stages up to the features on one sensor-frame ``cloud`` with a known ``pose``.

        ``timings`` and ``cpu_timings``, when given, receive the milliseconds (wall clock, process
        CPU) of each stage.
        """
        t, tc = time.perf_counter(), time.process_time()
        p = self._as_cloud(cloud)
        self._check_units(p)
        return self._segment(p, pose, timings, cpu_timings, (t, tc))

    def _segment(
        self,
        p: np.ndarray,
        pose: np.ndarray,
        timings: dict[str, float] | None,
        cpu_timings: dict[str, float] | None,
        start: tuple[float, float] | None = None,
    ) -> Segmentation:
        """:meth:`segment` of a cloud already through :meth:`_as_cloud` and :meth:`_check_units` (``start``: the
        wall and CPU clocks the first stage's time counts from)."""
        c = self.config
        t, tc = start if start is not None else (time.perf_counter(), time.process_time())
        timings = {} if timings is None else timings
        cpu = {} if cpu_timings is None else cpu_timings
        voxel_grid = self._voxel_grid()

        done: set[str] = set()

        def lap(name: str) -> None:  # (a stage timed in two parts adds them up)
            nonlocal t, tc
            now, now_c = time.perf_counter(), time.process_time()
            timings[name] = (now - t) * 1e3 + (timings[name] if name in done else 0.0)
            cpu[name] = (now_c - tc) * 1e3 + (cpu[name] if name in done else 0.0)
            done.add(name)
            t, tc = now, now_c

        pool = self._pool()
        # 1. region of interest, into the floor frame
        kept, index = crop(p, pose, c.roi, pool=pool)
        lap("roi")
        # 2. one point per 3 cm cell
        vox = voxel_grid(kept)
        lap("voxel")
        # 3. normals on the whole subsampled cloud, towards the sensor
        viewpoint = pose[:3, 3]
        grid = "grid" in (c.normals.method, c.clustering.method)
        pairs = voxel_grid.pairs(vox) if grid else None  # 26-neighbour voxel pairs, shared
        shell = self._shell_pairs(vox, viewpoint) if grid else None  # and the far voxels' 5x5x5 blocks, shared
        lap("pairs")
        # (with threads, the normals are computed beside steps 4, 5 and the first half of 6, which do not need them;
        # "normals" is then the time still waited for them afterwards)
        job = pool.submit(estimate_normals, vox.centroids, viewpoint, c.normals, pairs=pairs, shell=shell,
                          cells=vox.cells) if pool else None
        # 4. horizontal layers
        layers = assign_layers(vox.centroids[:, 2], c.roi.min_height, c.roi.max_height, c.layering)
        lap("layers")
        # 5. Euclidean clusters inside each layer
        labels, n_clusters, cut = cluster_layers(vox.centroids, layers, c.clustering, pairs=pairs, origin=viewpoint,
                                                 cells=vox.cells, shell=shell, return_cut=True)
        lap("clusters")
        # 6. HLSN descriptor per cluster: the part without the normals (and the clusters' centres)
        # first, while the normals may still be running, then their histograms
        shapes = cluster_shapes(vox.centroids, labels, n_clusters, viewpoint, c.features)
        centres = np.zeros((n_clusters, 3))
        clayers = np.zeros(n_clusters, dtype=np.int64)
        if n_clusters:
            keep, lab = shapes.keep, shapes.lab  # the clustered voxels and their clusters
            cnt = np.bincount(lab, minlength=n_clusters)
            for j in range(3):
                w = np.take(np.ascontiguousarray(vox.centroids[:, j]), keep)
                centres[:, j] = np.bincount(lab, weights=w, minlength=n_clusters) / cnt
            clayers[lab] = layers[keep]
        lap("features")
        normals = job.result() if job else estimate_normals(vox.centroids, viewpoint, c.normals, pairs=pairs, shell=shell,
                                                            cells=vox.cells)
        lap("normals")
        feats = shapes.features(normals)
        lap("features")
        return Segmentation(pose, kept, index, vox, normals, layers, labels, n_clusters, feats, centres, clayers, p, cut)

    def _shell_pairs(self, vox: Voxels, viewpoint: np.ndarray) -> NeighbourPairs | None:
        """The 5x5x5-block pairs of the voxels far enough for the depth-step rules of the normals or the clustering
        (``range_step > 0``; :func:`lsn.voxel_grid.shell_pairs`), or None when neither rule is on or no voxel is far."""
        n, cl = self.config.normals, self.config.clustering
        if not (n.range_step > 0 and n.method == "grid") and not (cl.range_step > 0 and cl.method == "grid"):
            return None
        p = vox.centroids
        r2 = sum((p[:, j] - float(viewpoint[j])) ** 2 for j in range(3))
        far = np.zeros(len(p), dtype=bool)
        if n.range_step > 0 and n.method == "grid":
            far |= n.range_step * r2 > n.far_step
        if cl.range_step > 0 and cl.method == "grid":
            far |= cl.range_link * cl.range_step * r2 > cl.threshold
        return self._voxel_grid().shell_pairs(vox, far) if far.any() else None

    # ------------------------------------------------------------------ training
    def cluster_labels(self, seg: Segmentation, point_labels: np.ndarray) -> np.ndarray:
        """Training label of each cluster from per-point labels of the input cloud.

        Returns
        -------
        ndarray of shape (n_clusters,) int64
            1 when at least ``label_purity`` of the cluster's points are people, 0 when at
            most ``1 - label_purity`` are, -1 (ambiguous, not used) otherwise.
        """
        lab = np.asarray(point_labels)
        s = self.config.input.pixel_stride
        if lab.ndim == 2 and s > 1:  # labels of an organised cloud: strided like the cloud
            lab = lab[::s, ::s]
        lab = lab.reshape(-1)
        if seg.n_clusters == 0:
            return np.zeros(0, dtype=np.int64)
        person = lab[seg.index] >= 0  # kept points
        cluster_of_point = seg.labels[seg.voxels.inverse]
        ok = cluster_of_point >= 0
        tot = np.bincount(cluster_of_point[ok], minlength=seg.n_clusters)
        pos = np.bincount(cluster_of_point[ok], weights=person[ok], minlength=seg.n_clusters)
        frac = pos / np.maximum(tot, 1)
        purity = self.config.decision.label_purity
        out = np.full(seg.n_clusters, -1, dtype=np.int64)
        out[frac >= purity] = 1
        out[frac <= 1.0 - purity] = 0
        return out

    def extract(self, frame: RGBDFrame, labels: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Features and training labels of the unambiguous clusters of one labelled frame.

        ``labels`` (per-point person ids, -1 none) replace ``frame.person_id`` when given.

        Returns
        -------
        x : ndarray of shape (c, n_features)
        y : ndarray of shape (c,) in {0, 1}
        """
        labels = frame.person_id if labels is None else labels
        if labels is None:
            raise InputError("extract: the frame has no per-point labels (person_id)")
        if np.size(labels) != np.size(frame.points) // 3:
            raise InputError(f"labels must have one entry per point ({np.size(frame.points) // 3}), got {np.size(labels)}")
        seg = self.segment(frame.points, validate_pose(frame.pose, "frame.pose"))
        y = self.cluster_labels(seg, np.asarray(labels).reshape(np.shape(frame.points)[:-1]))
        use = y >= 0
        return seg.features[use], y[use]

    def fit(self, frames: Sequence[RGBDFrame], labels: Sequence[np.ndarray] | None = None) -> SurfaceNormalDetector:
        """Train the forest on labelled frames.

        Parameters
        ----------
        frames : sequence of RGBDFrame
            Sensor-frame ``points``, sensor-to-floor ``pose`` and per-point ``person_id`` each
            (what :meth:`lsn.sim.DepthCamera.render` returns, or ``RGBDFrame(points, pose, person_id)``).
        labels : sequence of ndarray, optional
            Per-point person ids (-1 none) for each frame; defaults to ``frame.person_id``.
        """
        if labels is not None and len(labels) != len(frames):
            raise InputError(f"fit: {len(frames)} frames but {len(labels)} label arrays")
        xs, ys = [], []
        for k, frame in enumerate(frames):
            x, y = self.extract(frame, None if labels is None else labels[k])
            xs.append(x)
            ys.append(y)
        if not xs:
            raise InputError("fit: no frames")
        return self.fit_features(np.concatenate(xs), np.concatenate(ys))

    def fit_features(self, x: np.ndarray, y: np.ndarray) -> SurfaceNormalDetector:
        """Train the forest on already extracted cluster features ``x`` and labels ``y`` (0/1)."""
        names = feature_names(self.config.features)
        if x.ndim != 2 or x.shape[1] != len(names):
            raise InputError(f"fit_features: x must have {len(names)} columns ({self.config.features}), got {x.shape}")
        self.classifier_ = ForestClassifier(self.config.forest).fit(x, y)
        self.feature_names_ = names
        self.training_ = {"n_positive": int((y == 1).sum()), "n_negative": int((y == 0).sum())}
        return self

    # ------------------------------------------------------------------ detection
    def _require_fitted(self) -> ForestClassifier:
        if "classifier_" not in vars(self):
            raise NotFittedError("SurfaceNormalDetector: call fit() or load() first (or use SurfaceNormalDetector.default())")
        return self.classifier_

    def detect(
        self,
        cloud: np.ndarray,
        *,
        pose: np.ndarray | None = None,
        floor_plane: np.ndarray | Sequence[float] | None = None,
        auto_floor: bool = False,
        floor_tracker: FloorTracker | None = None,
        background: StaticBackground | None = None,
        return_clusters: bool = False,
    ) -> list[Detection]:
        """Find the people in one sensor-frame cloud.

        The sensor pose comes from exactly one of ``pose``, ``floor_plane``, ``auto_floor`` and
        ``floor_tracker``. For the frames of one camera in order, pass the same tracker to every
        call: the floor is fitted on the first frame, then checked cheaply and fitted again only
        when it no longer fits, and a frame whose fit fails keeps the last good floor::

            tracker = detector.floor_tracker()        # a FloorTracker(detector.config.floor)
            for cloud in clouds:
                people = detector.detect(cloud, floor_tracker=tracker)   # tracker.status_: "checked", ...

        Parameters
        ----------
        cloud : ndarray of shape (n, 3) or (h, w, 3), Open3D cloud or PointCloud2 message
            Sensor-frame points in metres; NaN / inf allowed (see :func:`lsn.io.inputs.as_points`).
        pose : ndarray of shape (4, 4), optional
            Sensor-to-floor transform.
        floor_plane : (4,) array, optional
            Floor plane ``a, b, c, d`` in the sensor frame, either sign.
        auto_floor : bool
            Estimate the floor from the cloud (:func:`lsn.rgbd.floor.estimate_floor`).
        floor_tracker : FloorTracker, optional
            The floor of a sequence (:class:`lsn.rgbd.floor.FloorTracker`), updated with this cloud.
        background : StaticBackground, optional
            What never moved in front of a fixed camera (:class:`lsn.background.StaticBackground`),
            updated with this cloud; detections standing on it are dropped unless their score is high.
        return_clusters : bool
            Fill :attr:`Detection.clusters` and :attr:`Detection.points`.

        Returns
        -------
        list of Detection
            Positions and boxes in the cloud's own frame; empty when nothing is in the ROI.

        Raises
        ------
        InputError
            A cloud of fewer than :data:`MIN_POINTS` finite points (empty, all NaN / inf), not in
            metres (checked before the floor is estimated), of another shape or dtype; not exactly
            one of ``pose``, ``floor_plane``, ``auto_floor``, ``floor_tracker``; a bad pose or plane; no
            floor found (with a tracker: in no frame so far).
        """
        clf = self._require_fitted()
        timings: dict[str, float] = {}
        cpu: dict[str, float] = {}
        self.timings_, self.cpu_timings_ = timings, cpu
        t0, c0 = time.perf_counter(), time.process_time()
        cloud = as_points(cloud)  # converted once, at the boundary
        p = None
        if not (auto_floor or floor_tracker is not None):  # (resolve_pose checks the cloud before it looks for the floor)
            p = self._as_cloud(cloud)
            self._check_units(p)
        pose_ = self.resolve_pose(cloud, pose=pose, floor_plane=floor_plane, auto_floor=auto_floor, floor_tracker=floor_tracker)
        t_pose, c_pose = time.perf_counter(), time.process_time()
        timings["pose"] = (t_pose - t0) * 1e3
        cpu["pose"] = (c_pose - c0) * 1e3
        self.last_pose_ = pose_
        p = self._as_cloud(cloud) if p is None else p
        seg = self._segment(p, pose_, timings, cpu, (t_pose, c_pose))  # (the cloud is checked: above or by resolve_pose)
        t, c = time.perf_counter(), time.process_time()
        prob = clf.predict_proba(seg.features) if seg.n_clusters else np.zeros(0)
        t1, c1 = time.perf_counter(), time.process_time()
        detections = self._assemble(seg, prob, return_clusters) if seg.n_clusters else []
        if background is not None:
            detections = background(cloud, pose_, detections)
        t2, c2 = time.perf_counter(), time.process_time()
        timings.update(forest=(t1 - t) * 1e3, assembly=(t2 - t1) * 1e3, total=(t2 - t0) * 1e3)
        cpu.update(forest=(c1 - c) * 1e3, assembly=(c2 - c1) * 1e3, total=(c2 - c0) * 1e3)
        return detections

    def _assemble(self, seg: Segmentation, prob: np.ndarray, return_clusters: bool) -> list[Detection]:
        c = self.config
        width = seg.features[:, self.feature_names_.index("width")]
        is_person = prob >= c.decision.threshold
        if c.decision.max_cluster_width > 0:
            is_person &= width <= c.decision.max_cluster_width
        person = np.flatnonzero(is_person)
        bridge = c.assembly.rule == "chain" and c.assembly.bridge_layers > 0 and len(person)
        cover = self._cover(seg, person, width, is_person) if bridge else None
        groups = assemble(seg.centres[person], seg.cluster_layers[person], c.layering.slice_height, c.assembly, cover,
                          scores=prob[person], widths=width[person])
        if c.decision.min_person_width > 0 and groups:
            groups = self._wide_enough(seg, person, groups, width, is_person)
        if not groups:
            return []
        back = invert_pose(seg.pose)
        # person of each kept point through its cluster (one gather, no per-person isin)
        person_of_cluster = np.full(seg.n_clusters + 1, -1, dtype=np.int64)
        person_of_cluster[person[np.concatenate(groups)]] = np.repeat(np.arange(len(groups)), [len(g) for g in groups])
        point_person = person_of_cluster[seg.labels][seg.voxels.inverse]  # label -1 -> last entry, -1; one point gather
        sel = np.flatnonzero(point_person >= 0)
        order = sel[stable_argsort(point_person[sel], len(groups))]
        bounds = np.searchsorted(point_person[order], np.arange(len(groups) + 1))
        # per person at once, a column at a time (axis-0 reductions of (n, 3) arrays are slow):
        # floor-frame mean and top, and the box of the input's own points (no transform back)
        starts = bounds[:-1]
        n_pts = np.diff(bounds).astype(np.float64)
        src = seg.index[order]
        # the input's coordinates by flat index (np.take of a strided column would copy all of it)
        flat = np.ascontiguousarray(seg.points).reshape(-1)
        src3 = src * 3
        sp = [np.take(flat, src3 + j).astype(np.float64, copy=False) for j in range(3)]
        mean_f = np.empty((len(groups), 3))
        box = np.empty((2, len(groups), 3))
        for j in range(3):
            fc = np.take(seg.kept[:, j], order)
            mean_f[:, j] = np.add.reduceat(fc, starts) / n_pts
            sc = sp[j]
            box[0, :, j] = np.minimum.reduceat(sc, starts)
            box[1, :, j] = np.maximum.reduceat(sc, starts)
            if j == 2:
                top = np.maximum.reduceat(fc, starts)
        position = transform_points(mean_f, back)  # row by row the same as one at a time
        out = []
        parts = []  # each kept person's cluster layers and floor centres, for the separation rule
        tall = c.roi.max_height - c.voxel.size  # a top this high may be a structure going on above the ROI
        above = None
        for k, g in enumerate(groups):
            if top[k] < c.decision.min_person_height:
                continue
            ids = person[g]
            if top[k] >= tall and c.decision.goes_on_above > 0:
                above = self._points_above(seg) if above is None else above
                if self._goes_on_above(seg, ids, above):
                    continue
            parts.append((seg.cluster_layers[ids], seg.centres[ids, :2]))
            pts_s = np.stack([col[bounds[k] : bounds[k + 1]] for col in sp], axis=1) if return_clusters else None
            det = Detection(
                position=position[k].copy(),
                box_min=box[0, k].copy(),
                box_max=box[1, k].copy(),
                height=float(top[k]),
                score=float(prob[ids].mean()),
                n_clusters=len(ids),
                floor_position=mean_f[k].copy(),
                clusters=[transform_points(seg.voxels.centroids[seg.labels == cid], back) for cid in ids] if return_clusters else None,
                points=pts_s,
                cluster_ids=ids if return_clusters else None,
            )
            out.append(det)
        out = _suppress_close(out, c.decision.min_separation, parts, c.decision)
        return _drop_short_near(out, c.assembly.min_clusters, c.assembly.head_chain_separation)

    def _points_above(self, seg: Segmentation) -> np.ndarray:
        """Floor-frame points (x, y, height above max_height) of the input above the ROI, up to ``goes_on_above``
        (the ROI's own crop, of the band over it)."""
        roi = self.config.roi
        band = replace(roi, min_height=roi.max_height, max_height=roi.max_height + self.config.decision.goes_on_above)
        kept, _ = crop(seg.points, seg.pose, band)
        kept[:, 2] -= roi.max_height
        return kept

    def _goes_on_above(self, seg: Segmentation, ids: np.ndarray, above: np.ndarray) -> bool:
        """Whether the cloud goes on above the person of clusters ``ids``: within ``goes_on_radius`` of the centre of
        its top cluster and of the cluster(s) of the layer below (a structure rising through the ROI is the chain
        itself; a hand reaching up a wall is not the head below it), at least 3 points in every 10 cm from the
        ROI's top up to ``goes_on_above`` over it (``above``: :meth:`_points_above`)."""
        d = self.config.decision
        if len(above) < 3:
            return False
        lay = seg.cluster_layers[ids]
        layers = np.unique(lay)[::-1][:2]  # the chain's top two layers
        n_slabs = max(int(round(d.goes_on_above / 0.1)), 1)
        for layer in layers:
            centre = seg.centres[ids[lay == layer], :2].mean(axis=0)
            off = above[:, :2] - centre
            near = above[np.einsum("ij,ij->i", off, off) <= d.goes_on_radius**2, 2]
            counts = np.bincount(np.minimum((near / d.goes_on_above * n_slabs).astype(np.int64), n_slabs - 1),
                                 minlength=n_slabs)
            if not np.all(counts >= 3):
                return False
        return True

    def _wide_enough(
        self, seg: Segmentation, person: np.ndarray, groups: list[np.ndarray], width: np.ndarray, is_person: np.ndarray
    ) -> list[np.ndarray]:
        """The groups whose widest cluster is at least ``min_person_width`` wide, or (``width_unless_hidden``) half hidden
        behind person clusters (``is_person``: of every cluster)."""
        d = self.config.decision
        narrow = [k for k, g in enumerate(groups) if width[person[g]].max() < d.min_person_width]
        if not narrow:
            return groups
        spared = set()
        if d.width_unless_hidden:
            ids = np.concatenate([person[groups[k]] for k in narrow])
            side = hidden_sides(seg.voxels.centroids, seg.labels, seg.cluster_layers, ids, seg.pose[:3, 3], seg.pose[:3, 2],
                                others=is_person)
            at = 0
            for k in narrow:
                n = len(groups[k])
                if 2 * int(np.count_nonzero(side[at : at + n])) >= n:
                    spared.add(k)
                at += n
        return [g for k, g in enumerate(groups) if k not in narrow or k in spared]

    def _cover(self, seg: Segmentation, person: np.ndarray, width: np.ndarray, is_person: np.ndarray) -> np.ndarray:
        """``cover[a, k]``: person cluster ``a``'s floor position lies, in layer ``k``, under a cluster too wide to be a person part.

        The covering clusters are those the ``max_cluster_width`` check left out, up to twice
        that wide: two people side by side whose torsos (or arms) touch form one such cluster
        in a layer or two, which cuts both chains; and the parts of such a cluster cut between
        bodies seen from above (``seg.cut``) that are no person parts (``is_person``, of every
        cluster): a body's half of a merged layer, its edge where the cut went, may score low (the
        parts of other cuts do not cover: a desk cut between a monitor and a chair bridged a chain
        of furniture into a false person). "Under" means inside the cluster's width
        (across the line of sight) and depth (along it) about its centre, plus 5 cm. ``width`` is
        the width feature of every cluster.
        """
        cover = np.zeros((len(person), int(seg.cluster_layers.max()) + 1), dtype=bool)
        limit = self.config.decision.max_cluster_width
        if limit <= 0:
            return cover
        depth = seg.features[:, self.feature_names_.index("depth")]
        other = np.flatnonzero(((width > limit) & (width <= 2.0 * limit)) | (seg.cut & ~is_person))
        if len(other) == 0:
            return cover
        centre = seg.centres[other, :2]
        u = seg.pose[:2, 3] - centre  # horizontal, towards the sensor
        u /= np.maximum(np.linalg.norm(u, axis=1, keepdims=True), 1e-9)
        d = seg.centres[person, None, :2] - centre[None]  # (person, other, 2)
        along = np.abs(np.einsum("pok,ok->po", d, u))
        across = np.abs(d[..., 0] * u[:, 1] - d[..., 1] * u[:, 0])
        inside = (across <= width[other] / 2 + 0.05) & (along <= depth[other] / 2 + 0.05)
        p_idx, o_idx = np.nonzero(inside)
        cover[p_idx, seg.cluster_layers[other][o_idx]] = True
        return cover

    # ------------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> None:
        """Write the fitted model (safe npz + JSON metadata) to ``path``."""
        clf = self._require_fitted()
        meta = {
            "detector": type(self).__name__,
            "config": to_dict(self.config),
            "feature_names": self.feature_names_,
            "training": self.training_,
        }
        save_model(path, clf.ensemble_, meta)

    @classmethod
    def load(cls, path: str | Path, config: SurfaceNormalConfig | None = None, *,
             pipeline: str | None = None) -> SurfaceNormalDetector:
        """Load a model file; ``config`` (e.g. a pipeline preset) must agree on the feature sections.

        ``pipeline``: the name or file of ``config``'s preset, to name it in the error when they disagree.

        Raises
        ------
        ModelFileError
            Corrupt, other format/version, another detector's model, or features that do not match.
        """
        ens, meta = load_model(path)
        if meta.get("detector") != cls.__name__:
            raise ModelFileError(f"{path}: a model of {meta.get('detector')!r}, not of {cls.__name__}")
        try:
            saved = from_dict(SurfaceNormalConfig, meta.get("config", {}))
        except ConfigError as exc:
            raise ModelFileError(f"{path}: its config does not fit this lsn: {exc}") from exc
        if config is None:
            config = saved
        else:
            diff = _differences(config, saved)
            if diff:
                name = pipeline or "PIPELINE"
                raise ModelFileError(
                    f"{path}: the model was trained with other settings than the pipeline: {'; '.join(diff)}; use a "
                    f"model trained with this pipeline (`lsn train rgbd --pipeline {name} --out FILE`, then --model FILE) "
                    "or the model's own settings"
                )
            config = replace(config, forest=saved.forest)
        names = feature_names(config.features)
        if meta.get("feature_names") != names or ens.n_features != len(names):
            raise ModelFileError(f"{path}: feature layout of the file does not match {config.features}")
        det = cls(config)
        det.classifier_ = ForestClassifier.from_ensemble(ens, config.forest)
        det.feature_names_ = names
        training = meta.get("training", {})
        det.training_ = dict(training) if isinstance(training, dict) else {}
        return det

    @classmethod
    def default(cls, config: SurfaceNormalConfig | None = None, *, pipeline: str | None = None) -> SurfaceNormalDetector:
        """The model shipped with lsn (trained on simulated scenes only); ``pipeline`` as in :meth:`load`."""
        if not DEFAULT_MODEL.is_file():
            raise ModelFileError(f"{DEFAULT_MODEL}: the default model is missing; make it with `lsn train rgbd`")
        return cls.load(DEFAULT_MODEL, config, pipeline=pipeline)


TRAINED_PIXEL_DEG = 0.0992
""":func:`pixel_step_deg` of the 640x480 Kinect v1 frames (525 px) the shipped models learnt from (the Xtion's 570 px:
0.0914; the centre pixel alone subtends 0.109 deg)."""
COARSE_PIXELS = 1.5
"""An organised cloud whose pixels are this many times coarser gets a warning (a Kinect v2 frame, 1.37 times, does not;
320x240, 2 times, does)."""


def is_coarse(step_deg: float, trained_deg: float = TRAINED_PIXEL_DEG) -> bool:
    """Whether pixels of ``step_deg`` are too coarse for a model that learnt from pixels of ``trained_deg``."""
    return step_deg > COARSE_PIXELS * trained_deg


def pixel_step_deg(arr: np.ndarray) -> float | None:
    """Median angle (deg) between the rays of horizontally neighbouring pixels of an organised (h, w, 3) cloud, from a
    few rows; None when fewer than 10 neighbouring pairs have returns."""
    h = arr.shape[0]
    if arr.ndim != 3 or h == 0 or arr.shape[1] < 2:
        return None
    angles = []
    for r in dict.fromkeys((h // 2, h // 3, 2 * h // 3)):
        row = np.asarray(arr[r], dtype=np.float64)
        norm = np.linalg.norm(row, axis=1)
        ok = np.isfinite(norm) & (norm > 0)
        pair = ok[:-1] & ok[1:]
        if not pair.any():
            continue
        u = row[:-1][pair] / norm[:-1][pair, None]
        v = row[1:][pair] / norm[1:][pair, None]
        angles.append(np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", u, v), -1.0, 1.0))))
    a = np.concatenate(angles) if angles else np.zeros(0)
    return float(np.median(a)) if len(a) >= 10 else None


def _suppress_close(detections: list[Detection], distance: float,
                    parts: list[tuple[np.ndarray, ...]] | None = None,
                    decision: DecisionConfig | None = None) -> list[Detection]:
    """Drop each detection within ``distance`` on the floor of one with more clusters (ties: higher score), unless the
    two stand side by side (:func:`_side_by_side`; ``parts``: each detection's cluster layers and floor centres)."""
    if distance <= 0 or len(detections) < 2:
        return detections
    order = sorted(range(len(detections)), key=lambda k: (-detections[k].n_clusters, -detections[k].score))
    kept: list[int] = []
    for k in order:
        xy = detections[k].floor_position[:2]
        if all(np.linalg.norm(xy - detections[q].floor_position[:2]) >= distance
               or (parts is not None and decision is not None and _side_by_side(detections, parts, k, q, decision))
               for q in kept):
            kept.append(k)
    return [detections[k] for k in sorted(kept)]


def _side_by_side(detections: list[Detection], parts: list[tuple[np.ndarray, ...]], a: int, b: int,
                  d: DecisionConfig) -> bool:
    """Whether people ``a`` and ``b`` are two neighbours touching: both reach ``side_by_side_height``, and in at least
    ``side_by_side_layers`` layers that both hold their clusters lie ``side_by_side_spacing`` apart (median)."""
    if d.side_by_side_layers <= 0 or min(detections[a].height, detections[b].height) < d.side_by_side_height:
        return False
    (la, ca), (lb, cb) = parts[a], parts[b]
    shared = np.intersect1d(la, lb)
    if len(shared) < d.side_by_side_layers:
        return False
    gaps = [np.linalg.norm(ca[la == k].mean(axis=0) - cb[lb == k].mean(axis=0)) for k in shared]
    return float(np.median(gaps)) >= d.side_by_side_spacing


def _drop_short_near(detections: list[Detection], min_clusters: int, distance: float) -> list[Detection]:
    """Drop each detection of fewer than ``min_clusters`` clusters (a head-topped pair) within ``distance`` on the floor
    of one of ``min_clusters`` or more (the head and shoulder of a body found beside it)."""
    full = [d.floor_position[:2] for d in detections if d.n_clusters >= min_clusters]
    if distance <= 0 or not full or len(full) == len(detections):
        return detections
    return [d for d in detections if d.n_clusters >= min_clusters
            or all(np.linalg.norm(d.floor_position[:2] - f) >= distance for f in full)]


def _differences(config: SurfaceNormalConfig, saved: SurfaceNormalConfig) -> list[str]:
    """The settings of the feature sections on which ``config`` and a model's ``saved`` config disagree, in words."""
    out = []
    for name in FEATURE_SECTIONS:
        mine, theirs = _comparable(getattr(config, name)), _comparable(getattr(saved, name))
        out += [f"{name}.{k} = {mine.get(k)!r} (the model: {theirs.get(k)!r})" for k in sorted(set(mine) | set(theirs))
                if mine.get(k) != theirs.get(k)]
    return out


def _comparable(section: Any) -> dict[str, Any]:
    return {k: v for k, v in to_dict(section).items() if k not in INTERCHANGEABLE}


__all__ = ["Detection", "RGBDFrame", "Segmentation", "SurfaceNormalDetector", "STAGES", "TreeEnsemble"]
