"""Training images for the voxel CNN from the simulator: candidate clusters of furnished rooms, labelled from the truth.

The shared real images (``voxel/dybedal``) come from a robot cell and an outdoor site with
"few foreign objects": a model trained on them alone takes tall thin structures it never saw
(door frames, shelves, a coat stand's pole) for people in both views (``results/voxel_sim``,
``results/tracking``). :func:`simulated_images` renders seeded rooms of :mod:`lsn.sim.rooms`
(laboratories, offices, living rooms, entrances; furniture, clutter, 1-6 people, mostly standing,
walking or carrying (:data:`POSE_WEIGHTS`); a fifth of the rooms empty) with 3, 4 or 6 depth sensors under the ceiling (Kinect v2, or
Kinect v1 in three rooms of ten; ring and tilt drawn per room), runs the detector's
own merge, clustering and candidate gates (:mod:`lsn.voxel`), and flattens every candidate:

* Human: most of its voxels are one person's, and it holds most of that person's voxels;
* NotHuman: at most ``mixed_share`` of its voxels are anyone's (furniture, walls, clutter);
* the rest (a person merged with furniture or another person) is left out, so the network is
  not taught to reject a person for what stands beside them.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from lsn.errors import InputError
from lsn.sim.camera import KINECT_V1, KINECT_V2, DepthSensorRig
from lsn.sim.frames import MultiDepthFrame
from lsn.sim.multi import ceiling_sensor_poses
from lsn.sim.rooms import make_scene
from lsn.voxel.clustering import Cluster, ClusterConfig, candidate_mask, cluster_voxels
from lsn.voxel.detector import VoxelDetectorConfig
from lsn.voxel.flatten import flatten_cluster
from lsn.voxel.merge import MergeConfig, merge_clouds, voxel_keys

__all__ = ["POSE_WEIGHTS", "ROOM_KINDS", "LabelledCandidates", "SimulatedImages", "cluster_keys", "holds_person", "label_candidates", "person_keys", "room_detector_config",
           "simulated_images"]

log = logging.getLogger(__name__)

ROOM_KINDS = ("laboratory", "office", "living_room", "entrance")
"""The room kinds :func:`simulated_images` draws from (the rooms a ceiling rig watches)."""

POSE_WEIGHTS = {"standing": 0.35, "walking": 0.35, "carrying": 0.12, "running": 0.05, "bending": 0.05,
                "crouching": 0.03, "sitting": 0.05}
"""The poses of the simulated people: those of the voxel paper's scenes (people standing, walking and carrying
things on the floor of a cell), with a few others; a sitter is mostly one cluster with the chair (left out)."""


def room_detector_config(bounds_min: np.ndarray, bounds_max: np.ndarray,
                         cluster: ClusterConfig | None = None) -> VoxelDetectorConfig:
    """The detector's volume of interest for a room: inside its walls (0.1 m in), 0.08-2.5 m above the floor."""
    lo, hi = np.asarray(bounds_min, dtype=np.float64), np.asarray(bounds_max, dtype=np.float64)
    merge = MergeConfig(volume_min=(float(lo[0]) + 0.1, float(lo[1]) + 0.1, 0.08),
                        volume_max=(float(hi[0]) - 0.1, float(hi[1]) - 0.1, 2.5))
    return VoxelDetectorConfig(merge=merge, cluster=cluster or ClusterConfig())


def cluster_keys(cluster: Cluster, shape: Sequence[int]) -> np.ndarray:
    """Flat voxel keys (sorted, unique) of a cluster in a grid of ``shape``."""
    ny, nz = int(shape[1]), int(shape[2])
    i = cluster.indices
    return np.unique((i[:, 0] * ny + i[:, 1]) * nz + i[:, 2])


def person_keys(frame: MultiDepthFrame, merge: MergeConfig, person_id: int) -> np.ndarray:
    """Flat voxel keys (sorted, unique) of one simulated person's points over every sensor of ``frame``."""
    clouds = [f.points[f.person_id == person_id] for f in frame.frames]
    keys, _ = voxel_keys(clouds, [f.pose for f in frame.frames], merge)
    return np.unique(keys)


@dataclass
class LabelledCandidates:
    """The flattened candidates of one frame (:func:`label_candidates`).

    Attributes
    ----------
    images : list of ndarray
        Two (xz, yz) per kept candidate.
    labels : list of int
        1 = Human, per image.
    centres : list of ndarray of shape (3,)
        The candidate's centre (floor frame), per image.
    stats : dict
        ``human``, ``not_human`` and ``mixed`` (left out) candidates.
    """

    images: list[np.ndarray]
    labels: list[int]
    centres: list[np.ndarray]
    stats: dict[str, int]


def label_candidates(frame: MultiDepthFrame, config: VoxelDetectorConfig, mixed_share: float | None = 0.1,
                     max_negatives: int | None = None, rng: np.random.Generator | None = None
                     ) -> LabelledCandidates:
    """The flattened candidates of one simulated frame, labelled from its truth (see the module docstring).

    Parameters
    ----------
    frame : MultiDepthFrame
    config : VoxelDetectorConfig
        Merge and cluster settings (the detector's own stages make the candidates).
    mixed_share : float or None
        A candidate that is not Human is NotHuman when at most this share of its voxels is a
        person's, and left out otherwise; None: every candidate that is not Human is NotHuman.
    max_negatives : int or None
        Keep at most this many NotHuman candidates, drawn with ``rng`` (None: all).
    rng : numpy.random.Generator, optional
        Needed with ``max_negatives``.

    Returns
    -------
    LabelledCandidates
    """
    cloud = merge_clouds(frame.points, frame.poses, config.merge)
    clusters = cluster_voxels(cloud, config.cluster)
    candidates = np.flatnonzero(candidate_mask(clusters, config.cluster))
    people = [person_keys(frame, config.merge, p.person_id) for p in frame.people]
    anyone = np.unique(np.concatenate(people)) if people else np.zeros(0, dtype=np.int64)
    stats = {"human": 0, "not_human": 0, "mixed": 0}
    kept: list[tuple[int, int]] = []  # (cluster, label)
    for i in candidates:
        ck = cluster_keys(clusters[int(i)], cloud.shape)
        if any(holds_person(pk, ck) for pk in people):
            kept.append((int(i), 1))
        elif mixed_share is None or len(np.intersect1d(anyone, ck, assume_unique=True)) <= mixed_share * len(ck):
            kept.append((int(i), 0))
        else:
            stats["mixed"] += 1
    negatives = [j for j, (_, label) in enumerate(kept) if label == 0]
    if max_negatives is not None and len(negatives) > max_negatives:
        if rng is None:
            raise InputError("label_candidates: max_negatives needs an rng")
        drop = set(rng.choice(negatives, len(negatives) - max_negatives, replace=False).tolist())
        kept = [kl for j, kl in enumerate(kept) if j not in drop]
    out = LabelledCandidates([], [], [], stats)
    for i, label in kept:
        stats["human" if label else "not_human"] += 1
        for img in flatten_cluster(clusters[i]):
            out.images.append(img)
            out.labels.append(label)
            out.centres.append(clusters[i].center)
    return out


def holds_person(pk: np.ndarray, ck: np.ndarray) -> bool:
    """Most of the cluster ``ck`` is the person ``pk`` and it holds most of the person."""
    both = len(np.intersect1d(pk, ck, assume_unique=True))
    return both >= 0.5 * max(len(ck), 1) and both >= 0.5 * max(len(pk), 1)


@dataclass
class SimulatedImages:
    """Labelled flattened candidates of simulated rooms (:func:`simulated_images`).

    Attributes
    ----------
    images : list of ndarray
    labels : ndarray of int64 (1 = Human)
    stats : dict
        Frames, rooms by kind, candidates by label (``mixed``: left out).
    """

    images: list[np.ndarray]
    labels: np.ndarray
    stats: dict = field(default_factory=dict)


def simulated_images(n_frames: int, seed: int = 0, kinds: Sequence[str] = ROOM_KINDS, empty_share: float = 0.2,
                     max_people: int = 6, max_negatives: int | None = 6, cluster: ClusterConfig | None = None
                     ) -> SimulatedImages:
    """Render ``n_frames`` seeded rooms with a ceiling rig and label their candidates (see the module docstring).

    The candidates are the paper's clusters, not cut between touching people (``cluster``'s
    default: ``ClusterConfig(split_width=0)``): the shipped model was trained on them, and the
    parts the detector cuts at detection time are single people like the clusters of people
    who stand apart. At most ``max_negatives`` NotHuman candidates a frame are kept (drawn at random), so that the
    rooms' many furniture clusters do not outweigh their people. Frame ``k`` draws from
    ``numpy.random.default_rng([seed, k])``: the same seed gives the same
    images, and frames of another seed share none of them.
    """
    if n_frames < 0:
        raise InputError(f"simulated_images: n_frames must be >= 0, got {n_frames}")
    bad = [k for k in kinds if k not in ROOM_KINDS]
    if bad or not kinds:
        raise InputError(f"simulated_images: room kinds must be some of {ROOM_KINDS}, got {list(kinds)}")
    if not 0.0 <= empty_share <= 1.0 or max_people < 1:
        raise InputError("simulated_images: need 0 <= empty_share <= 1 and max_people >= 1")
    images: list[np.ndarray] = []
    labels: list[int] = []
    stats: dict = {"frames": n_frames, "seed": seed, "rooms": {}, "human": 0, "not_human": 0, "mixed": 0}
    for k in range(n_frames):
        rng = np.random.default_rng([seed, k])
        kind = str(rng.choice(list(kinds)))
        empty = bool(rng.random() < empty_share)
        scene = make_scene(f"{kind}_empty" if empty else kind, rng,
                           n_people=None if empty else int(rng.integers(1, max_people + 1)),
                           pose_weights=None if empty else POSE_WEIGHTS)
        poses = ceiling_sensor_poses(scene.bounds_min, scene.bounds_max, int(rng.choice([3, 4, 6])),
                                     ring=float(rng.uniform(0.3, 0.5)), aim=float(rng.uniform(0.05, 0.2)))
        rig = DepthSensorRig(poses, KINECT_V2 if rng.random() < 0.7 else KINECT_V1)
        frame = rig.render(scene, rng)
        cfg = room_detector_config(scene.bounds_min, scene.bounds_max,
                                   cluster if cluster is not None else ClusterConfig(split_width=0.0))
        got = label_candidates(frame, cfg, max_negatives=max_negatives, rng=rng)
        images.extend(got.images)
        labels.extend(got.labels)
        st = got.stats
        stats["rooms"][kind] = stats["rooms"].get(kind, 0) + 1
        for key in ("human", "not_human", "mixed"):
            stats[key] += st[key]
        log.debug("frame %d (%s%s): %s", k, kind, ", empty" if empty else "", st)
    return SimulatedImages(images, np.asarray(labels, dtype=np.int64), stats)
