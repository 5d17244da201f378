"""The RGB-D (local surface normals) paper's studies: simulated data and the per-job computations.

Each public function here is one job of :class:`lsn.studies.runner.StudyRunner` (module level,
importable, arguments that hash well for joblib.Memory: ints, floats, strings, tuples).

* :func:`slice_features`: the clusters of simulated frames of one person (and a room's
  furniture) at every slice height, for one occlusion level (Objective 1);
* :func:`cv_error`: 10-fold grouped cross-validated classification error of the forest on them;
* :func:`detection_case`: one subject's frames of one test case of Table 1 (Objective 2);
* :func:`search_run`: one run of the apartment search scenario of Table 2 (Objective 3);
* :func:`compare_classifiers`: random forest, AdaBoost and an SVM on the same folds.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from lsn.errors import InputError
from lsn.eval.matching import match_positions
from lsn.rgbd.config import SurfaceNormalConfig
from lsn.rgbd.detector import MIN_POINTS, SurfaceNormalDetector
from lsn.rgbd.features import FeatureConfig, feature_names
from lsn.rgbd.forest import ForestConfig
from lsn.sim import furniture
from lsn.sim.camera import KINECT_V1, KINECT_V1_LITERATURE, DepthCamera, DepthCameraConfig, robot_camera_pose
from lsn.sim.composite import composite, free_positions
from lsn.sim.motion import PeopleTrack, SensorPath, Stander, Walker, free_floor_obstacles
from lsn.sim.occlusion import add_person_behind_cupboard, occlude_person
from lsn.sim.people import BodyShape, make_person, sample_body
from lsn.sim.raycast import RayCaster, person_sight_counts
from lsn.sim.rooms import apartment_route, make_apartment, make_scene
from lsn.sim.scene import ObjectClass, Scene
from lsn.studies.rgbd_evaluation import EvalSample, score, split_truth
from lsn.studies.rgbd_training import TrainingConfig, saw_something, simulate_frames

log = logging.getLogger(__name__)

OCCLUSION_LEVELS: tuple[float, ...] = (0.0, 0.5, 0.7)
CASES: tuple[str, ...] = ("standing", "sitting", "occluded", "not_moving", "walking", "running")
PAPER_TABLE2: tuple[tuple[int, int, int, int, int], ...] = (
    (3, 2, 0, 0, 2), (3, 1, 1, 1, 2), (2, 2, 1, 0, 1), (3, 2, 0, 0, 2), (2, 1, 1, 1, 2),
    (2, 2, 1, 0, 1), (2, 1, 1, 1, 1), (3, 2, 0, 0, 2), (3, 1, 0, 1, 2), (3, 1, 0, 1, 1))
"""The paper's Table 2 per run: TP standing, TP sitting, FN standing, FN sitting, FP (run 2 as printed)."""
PAPER_TABLE1: dict[str, float] = {"standing": 87.29, "sitting": 74.94, "occluded": 82.35, "not_moving": 87.29,
                                  "walking": 86.32, "running": 86.71}


# ----------------------------------------------------------------------------- shared helpers


def _detector(slice_height: float | None = None, extra: bool | None = None) -> SurfaceNormalDetector:
    """A detector with the shipped defaults, optionally another slice height / descriptor (not fitted)."""
    cfg = SurfaceNormalConfig()
    if slice_height is not None:
        cfg = dataclasses.replace(cfg, layering=dataclasses.replace(cfg.layering, slice_height=float(slice_height)))
    if extra is not None:
        cfg = dataclasses.replace(cfg, features=dataclasses.replace(cfg.features, extra=bool(extra)))
    return SurfaceNormalDetector(cfg)


@functools.lru_cache(maxsize=2)
def _fitted_detector(model: str = "") -> SurfaceNormalDetector:
    """The shipped (or ``model``'s) detector, loaded once per worker process.

    Loading rebuilds the forest's compiled trees (about a second); a study's jobs run many per
    worker, and ``detect`` keeps no state between frames but its timings.
    """
    return SurfaceNormalDetector.load(model) if model else SurfaceNormalDetector.default()


def _clear(xy: np.ndarray, rects: list[tuple[np.ndarray, np.ndarray]], r: float, lo: np.ndarray, hi: np.ndarray) -> bool:
    if np.any(xy - r < lo) or np.any(xy + r > hi):
        return False
    return all(np.any(xy + r < a) or np.any(xy - r > b) for a, b in rects)


def _spot_in_view(rng: np.random.Generator, rects: list, lo: np.ndarray, hi: np.ndarray, cam_xy: np.ndarray,
                  cam_yaw: float, *, distance: tuple[float, float] = (1.2, 4.5), fov: float = math.radians(50),
                  r: float = 0.35, tries: int = 300) -> np.ndarray | None:
    """A free floor point ``distance`` from the camera inside its horizontal field of view."""
    for _ in range(tries):
        d = rng.uniform(*distance)
        b = cam_yaw + rng.uniform(-fov / 2, fov / 2)
        xy = cam_xy + d * np.array([math.cos(b), math.sin(b)])
        if _clear(xy, rects, r, lo, hi):
            return xy
    return None


def _corner_camera(rng: np.random.Generator, scene: Scene, height: tuple[float, float] = (1.0, 1.4)
                   ) -> tuple[np.ndarray, np.ndarray, float]:
    """A still robot camera near a random corner of the room, looking across it: (pose, xy, yaw)."""
    lo, hi = np.asarray(scene.bounds_min[:2]), np.asarray(scene.bounds_max[:2])
    rects = free_floor_obstacles(scene)
    centre = (lo + hi) / 2
    for _ in range(100):
        c = np.array([rng.choice([lo[0] + 0.4, hi[0] - 0.4]), rng.choice([lo[1] + 0.4, hi[1] - 0.4])])
        c = c + rng.uniform(-0.2, 0.2, 2) * (centre - c) / np.maximum(np.abs(centre - c), 1e-6)
        if _clear(c, rects, 0.25, lo, hi):
            break
    yaw = math.atan2(centre[1] - c[1], centre[0] - c[0]) + float(rng.normal(0, 0.1))
    pose = robot_camera_pose(float(c[0]), float(c[1]), yaw, height=float(rng.uniform(*height)),
                             tilt=math.radians(float(rng.uniform(5, 15))))
    return pose, c, yaw


def _in_view(xy: np.ndarray, cam_xy: np.ndarray, cam_yaw: float, distance: tuple[float, float] = (0.7, 4.8),
             half_fov: float = math.radians(30)) -> bool:
    d = np.asarray(xy) - cam_xy
    r = float(np.hypot(*d))
    b = math.atan2(d[1], d[0]) - cam_yaw
    return distance[0] <= r <= distance[1] and abs(math.atan2(math.sin(b), math.cos(b))) <= half_fov


def _view_path(room: _Room, n: int = 10) -> np.ndarray:
    """Waypoints (k, 2) on free floor inside the camera's view, 1.0-4.6 m away, legs >= 1 m with a free midpoint.

    On a real background's small free floor a path stuck at its first point starts again elsewhere.
    """
    for _ in range(1 if room.free is None else 20):
        pts: list[np.ndarray] = []
        for _ in range(60 * n):
            if len(pts) == n:
                break
            p = room.free_spot(distance=(1.0, 4.6), fov=math.radians(60), r=0.3)
            if p is None:
                break
            if pts and (np.linalg.norm(p - pts[-1]) < 1.0 or not room.is_free((p + pts[-1]) / 2)):
                continue
            pts.append(p)
        if len(pts) >= 2:
            return np.array(pts)
    raise InputError("no free path in the camera's view")


def _with(scene: Scene, objects: list, people: list) -> Scene:
    return Scene(kind=scene.kind, objects=list(scene.objects) + list(objects), people=list(scene.people) + list(people),
                 bounds_min=scene.bounds_min.copy(), bounds_max=scene.bounds_max.copy())


def subjects(n: int, seed: int) -> list[BodyShape]:
    """``n`` simulated subjects of varied build and height (BodyShape), reproducible from ``seed``.

    Heights are spread evenly over 1.55-1.92 m (shuffled), builds over 0.1-0.9, sexes alternate.
    """
    rng = np.random.default_rng([seed, 7])
    heights = rng.permutation(np.linspace(1.55, 1.92, n))
    builds = rng.permutation(np.linspace(0.1, 0.9, n))
    out = []
    for k in range(n):
        b = sample_body(rng)
        fields = {f.name for f in dataclasses.fields(b)}
        changes: dict[str, Any] = {}
        if "height" in fields:
            changes["height"] = float(heights[k])
        if "build" in fields:
            changes["build"] = float(builds[k])
        out.append(dataclasses.replace(b, **changes))
    return out


# ----------------------------------------------------------------------------- Objective 1: slice height


def _occlusion_scene(rng: np.random.Generator, kind: str, min_unobstructed: float = 0.8) -> tuple[Scene, np.ndarray]:
    """A furnished people-free room with one standing person in a robot camera's view: (scene, pose).

    The furniture blocks at most ``1 - min_unobstructed`` of the person's lines of sight, so that
    the occlusion levels are the cupboard's.
    """
    for _ in range(20):
        scene = make_scene(f"{kind}_empty", rng, ceiling=False)
        pose, cam_xy, yaw = _corner_camera(rng, scene)
        lo, hi = np.asarray(scene.bounds_min[:2]), np.asarray(scene.bounds_max[:2])
        xy = _spot_in_view(rng, free_floor_obstacles(scene), lo, hi, cam_xy, yaw, distance=(2.0, 4.5), fov=math.radians(40))
        if xy is None:
            continue
        pose_name = str(rng.choice(["standing", "standing", "walking"]))
        facing = float(rng.uniform(-math.pi, math.pi))
        objs, truth = make_person(0, sample_body(rng), pose_name, xy, facing, phase=float(rng.random()), rng=rng)
        scene = _with(scene, objs, [truth])
        if _unobstructed(scene, pose) >= min_unobstructed:
            return scene, pose
    raise InputError(f"no free spot in sight for a person in {kind} rooms")


def _unobstructed(scene: Scene, pose: np.ndarray) -> float:
    """Fraction of person 0's lines of sight that the rest of the scene does not block."""
    _, t_p, t_o = person_sight_counts(RayCaster(scene), DepthCamera(), pose, 0)
    seen = np.isfinite(t_p)
    return float(np.mean(t_p[seen] < t_o[seen])) if seen.any() else 0.0


#: Where the slice-height study's cupboard stands: ``apart`` 25-60 cm in front of the circle around
#: the person's box (no cluster holds both), ``contact`` 0-5 cm in front of the body above the
#: shins (the paper's Fig. 3: mixed person/cupboard clusters form at large slice heights).
OCCLUDER_SETUPS: dict[str, dict[str, Any]] = {
    "apart": {"clearance": (0.25, 0.6), "clearance_from": "box"},
    "contact": {"clearance": (0.0, 0.05), "clearance_from": "body"},
}
#: How a slice-height cluster is labelled: ``majority``, person when at least half its points are;
#: ``any``, person when any point is (the paper's positives are the clusters its segmentation cut
#: from the person, whatever else they hold, so a person/cupboard cluster is a person).
LABEL_RULES: tuple[str, ...] = ("majority", "any")


@functools.lru_cache(maxsize=2)
def _backgrounds(name: str) -> tuple[Any, ...]:
    """The real people-free clouds of one scene of :data:`lsn.studies.rgbd_composite.SPLITS`, loaded once per process."""
    from lsn.studies.rgbd_composite import load_backgrounds  # lazy: reads the data folder

    return tuple(load_backgrounds((name,)))


def _composite_scene(rng: np.random.Generator, background: Any, distance: tuple[float, float] = (2.0, 4.8)) -> Scene:
    """One standing or walking person on the real free floor of ``background``, ``distance`` m from its camera."""
    free = free_positions(background)
    cam = background.pose[:2, 3]
    d = np.linalg.norm(free - cam, axis=1)
    free = free[(d >= distance[0]) & (d <= distance[1])]
    if not len(free):
        raise InputError(f"background {background.name}: no free floor {distance} m from the camera")
    xy = free[int(rng.integers(len(free)))] + rng.uniform(-0.05, 0.05, 2)
    pose_name = str(rng.choice(["standing", "standing", "walking"]))
    facing = float(rng.uniform(-math.pi, math.pi))
    objs, truth = make_person(0, sample_body(rng), pose_name, xy, facing, phase=float(rng.random()), rng=rng)
    return Scene(kind=f"composite:{background.name}", objects=list(objs), people=[truth])


def slice_features(level: float, chunk: int, n_frames: int, heights: tuple[float, ...], seed: int,
                   noise: float = 0.01, setup: str = "apart", labels: str = "majority", background: str = ""
                   ) -> dict[float, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Cluster features and labels of ``n_frames`` simulated frames at every slice height, one occlusion level.

    Frame ``i`` of chunk ``chunk`` is drawn from seed ``(seed, chunk, i)`` whatever the level, so the
    three levels see the same rooms, people and camera poses; ``level`` > 0 adds a cupboard hiding
    that fraction of the person (:func:`lsn.sim.occlusion.occlude_person`), placed as
    :data:`OCCLUDER_SETUPS` ``[setup]`` says. Gaussian noise of ``noise`` m is added to every
    simulated point on top of the Kinect model (the paper added noise too, of a level it does
    not give). Without ``background`` the frames are furnished simulated rooms whose furniture
    blocks at most 20 % of the person (the occlusion levels are the cupboard's); with it (a scene
    of :data:`lsn.studies.rgbd_composite.SPLITS`, e.g. "office") the person and cupboard are
    rendered into that real people-free Kinect cloud (:func:`lsn.sim.composite.composite`), the
    real points keeping their own noise. Clusters are labelled by :data:`LABEL_RULES` ``labels``;
    every cluster is used, mixed person/cupboard clusters included.

    Returns
    -------
    dict of float to (x, y, group, mixed)
        Per slice height: features (n, f), labels (n,) in {0, 1}, frame number (n,) (the CV groups),
        and whether the cluster holds both person and cupboard points (n,) in {0, 1}.
    """
    if setup not in OCCLUDER_SETUPS:
        raise InputError(f"setup must be one of {tuple(OCCLUDER_SETUPS)}, got {setup!r}")
    if labels not in LABEL_RULES:
        raise InputError(f"labels must be one of {LABEL_RULES}, got {labels!r}")
    camera = DepthCamera()
    detectors = {h: _detector(h) for h in heights}
    out: dict[float, list] = {h: [] for h in heights}
    kinds = ("office", "laboratory", "living_room", "corridor", "entrance")
    bgs = _backgrounds(background) if background else ()
    for i in range(n_frames):
        k = chunk * n_frames + i
        rng = np.random.default_rng([seed, chunk, i])
        bg = bgs[k % len(bgs)] if bgs else None
        if bg is None:
            scene, pose = _occlusion_scene(rng, kinds[k % len(kinds)])
        else:
            scene, pose = _composite_scene(rng, bg), bg.pose
        render_rng = np.random.default_rng([seed, chunk, i, int(round(level * 100))])
        if level > 0:
            scene = occlude_person(scene, 0, pose, level, render_rng, **OCCLUDER_SETUPS[setup])
        if bg is None:
            frame = camera.render(scene, pose, render_rng, visibility=False)
            cloud = frame.points + render_rng.normal(0.0, noise, frame.points.shape).astype(frame.points.dtype)
        else:
            frame = composite(bg, scene, render_rng, camera=camera, visibility=False)
            simulated = (frame.object_class >= 0)[..., None]
            cloud = frame.points + simulated * render_rng.normal(0.0, noise, frame.points.shape)
        pid = frame.person_id.reshape(-1)
        occ = frame.object_class.reshape(-1) == int(ObjectClass.OCCLUDER)
        for h, det in detectors.items():
            seg = det.segment(cloud, frame.pose)
            if seg.n_clusters == 0:
                continue
            person = pid[seg.index] >= 0
            cupboard = occ[seg.index]
            cl = seg.labels[seg.voxels.inverse]
            ok = cl >= 0
            tot = np.bincount(cl[ok], minlength=seg.n_clusters)
            pos = np.bincount(cl[ok], weights=person[ok], minlength=seg.n_clusters)
            cup = np.bincount(cl[ok], weights=cupboard[ok], minlength=seg.n_clusters)
            share = pos / np.maximum(tot, 1)
            y = (share >= 0.5 if labels == "majority" else pos > 0).astype(np.int64)
            mixed = ((pos > 0) & (cup > 0)).astype(np.int64)
            out[h].append((seg.features.astype(np.float32), y, np.full(seg.n_clusters, k), mixed))
    return {h: (np.concatenate([a for a, _, _, _ in v]) if v else np.zeros((0, 0), np.float32),
                np.concatenate([b for _, b, _, _ in v]) if v else np.zeros(0, np.int64),
                np.concatenate([c for _, _, c, _ in v]) if v else np.zeros(0, np.int64),
                np.concatenate([m for _, _, _, m in v]) if v else np.zeros(0, np.int64)) for h, v in out.items()}


def _balance(x: np.ndarray, y: np.ndarray, g: np.ndarray, ratio: float, rng: np.random.Generator):
    """Keep all positives and at most ``ratio`` x as many negatives (drawn at random)."""
    pos, neg = np.flatnonzero(y == 1), np.flatnonzero(y == 0)
    k = int(min(len(neg), max(1, round(ratio * len(pos)))))
    keep = np.sort(np.concatenate([pos, rng.choice(neg, k, replace=False)]))
    return x[keep], y[keep], g[keep]


def _model(name: str, seed: int, n_estimators: int) -> Any:
    # lazy: these scikit-learn estimators add about half a second of imports, which only the classifier studies need
    from sklearn.ensemble import AdaBoostClassifier, RandomForestClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.svm import SVC

    if name == "random_forest":
        c = ForestConfig(n_estimators=n_estimators, seed=seed)
        return RandomForestClassifier(n_estimators=c.n_estimators, max_depth=c.max_depth,
                                      min_samples_leaf=c.min_samples_leaf, max_features=c.max_features,
                                      class_weight="balanced" if c.balanced else None, random_state=seed, n_jobs=1)
    if name == "adaboost":
        return AdaBoostClassifier(n_estimators=100, random_state=seed)
    if name == "svm":
        return make_pipeline(StandardScaler(), SVC(kernel="rbf", C=10.0, gamma="scale", class_weight="balanced",
                                                   random_state=seed))
    raise InputError(f"unknown classifier {name!r}")


def cv_error(x: np.ndarray, y: np.ndarray, groups: np.ndarray, folds: int, seed: int, *,
             classifier: str = "random_forest", n_estimators: int = 60, neg_ratio: float = 2.0,
             columns: tuple[int, ...] | None = None) -> list[dict[str, float]]:
    """Grouped stratified k-fold CV (no frame split across folds): per fold error, balanced error, sizes.

    ``neg_ratio`` keeps at most that many negatives per positive (drawn with ``seed``) before the
    folds are dealt; ``columns`` selects feature columns (None: all).
    """
    from sklearn.model_selection import StratifiedGroupKFold  # lazy: see _model

    rng = np.random.default_rng(seed)
    if columns is not None:
        x = x[:, list(columns)]
    if neg_ratio > 0:
        x, y, groups = _balance(x, y, groups, neg_ratio, rng)
    cv = StratifiedGroupKFold(n_splits=folds, shuffle=True, random_state=seed)
    out = []
    for k, (tr, te) in enumerate(cv.split(x, y, groups)):
        if len(np.unique(y[tr])) < 2 or len(te) == 0:
            continue
        model = _model(classifier, seed + k, n_estimators).fit(x[tr], y[tr])
        p = model.predict(x[te])
        t = y[te]
        fnr = float(np.mean(p[t == 1] != 1)) if np.any(t == 1) else float("nan")
        fpr = float(np.mean(p[t == 0] != 0)) if np.any(t == 0) else float("nan")
        out.append({"fold": k, "n_test": int(len(te)), "n_test_positive": int((t == 1).sum()),
                    "error": float(np.mean(p != t)), "balanced_error": float(np.nanmean([fnr, fpr])),
                    "miss_rate": fnr, "false_alarm_rate": fpr})
    return out


def slice_cv(level: float, height: float, parts: list, folds: int, seed: int, n_estimators: int,
             neg_ratio: float) -> list[dict[str, float]]:
    """:func:`cv_error` of one (slice height, level): ``parts`` are that height's (x, y, group) of each chunk."""
    x = np.concatenate([p[0] for p in parts if len(p[1])])
    y = np.concatenate([p[1] for p in parts if len(p[1])])
    g = np.concatenate([p[2] for p in parts if len(p[1])])
    mixed = np.concatenate([p[3] for p in parts if len(p[1])])
    rows = cv_error(x, y, g, folds, seed, n_estimators=n_estimators, neg_ratio=neg_ratio)
    n_pos = int((y == 1).sum())
    for r in rows:
        r.update({"slice_height": height, "occlusion": level, "n_clusters": int(len(y)), "n_positive": n_pos,
                  "n_mixed": int(mixed.sum()), "n_mixed_positive": int((mixed & (y == 1)).sum())})
    return rows


# ----------------------------------------------------------------------------- Objective 2: Table 1


@dataclass
class _Room:
    """One subject's Table 1 set-up: the empty room, the still camera, and where the subject is now.

    The cases move the subject by setting ``spot`` (with ``facing``, ``phase`` and ``seed``, the
    seed of the subject's own draws there); the shared loop of :func:`detection_case` sets
    ``spot`` to None to ask for a new one.
    """

    body: BodyShape
    rng: np.random.Generator
    base: Scene
    pose: np.ndarray
    cam_xy: np.ndarray
    cam_yaw: float
    rects: list[tuple[np.ndarray, np.ndarray]]
    spot: np.ndarray | None = None
    facing: float = 0.0
    phase: float = 0.0
    seed: int = 0
    background: Any = None  # a real people-free cloud (lsn.sim.composite.Background): composite frames
    free: np.ndarray | None = None  # the background's free floor cells (k, 2), where people may stand

    @property
    def lo(self) -> np.ndarray:
        return np.asarray(self.base.bounds_min[:2])

    @property
    def hi(self) -> np.ndarray:
        return np.asarray(self.base.bounds_max[:2])

    def free_spot(self, distance: tuple[float, float] = (1.2, 4.5), fov: float = math.radians(50),
                  r: float = 0.35) -> np.ndarray | None:
        """A free floor point ``distance`` m from the camera in its field of view (None: none found).

        Simulated rooms: :func:`_spot_in_view`; a real background: one of its free floor cells.
        """
        if self.free is None:
            return _spot_in_view(self.rng, self.rects, self.lo, self.hi, self.cam_xy, self.cam_yaw, distance=distance,
                                 fov=fov, r=r)
        d = self.free - self.cam_xy
        b = np.arctan2(d[:, 1], d[:, 0]) - self.cam_yaw
        r_ = np.hypot(d[:, 0], d[:, 1])
        ok = (r_ >= distance[0]) & (r_ <= distance[1]) & (np.abs(np.arctan2(np.sin(b), np.cos(b))) <= fov / 2)
        cells = self.free[ok]
        if not len(cells):
            return None
        return cells[int(self.rng.integers(len(cells)))] + self.rng.uniform(-0.05, 0.05, 2)

    def is_free(self, xy: np.ndarray, r: float = 0.25) -> bool:
        """Whether a body ``r`` m wide fits at ``xy`` (a real background: ``xy`` lies on a free floor cell)."""
        if self.free is None:
            return _clear(xy, self.rects, r, self.lo, self.hi)
        return bool(np.min(np.linalg.norm(self.free - np.asarray(xy)[:2], axis=1)) <= 0.1) if len(self.free) else False


def _still_spots(room: _Room, n_frames: int, distance: tuple[float, float]) -> Iterator[np.random.Generator]:
    """The still cases' attempts: a new random spot and facing every 5 attempts (or when asked); the spot's generator."""
    for k in range(10 * n_frames):
        if k % 5 == 0 or room.spot is None:
            room.spot = room.free_spot(distance)
            room.facing = float(room.rng.uniform(-math.pi, math.pi))
            room.phase = float(room.rng.random())
            room.seed = int(room.rng.integers(1 << 30))
        if room.spot is not None:
            yield np.random.default_rng(room.seed)


def _standing(room: _Room, n_frames: int) -> Iterator[Scene]:
    """Standing on a random spot, a new spot and facing every 5 frames."""
    for prng in _still_spots(room, n_frames, (1.2, 4.5)):
        objs, truth = make_person(0, room.body, "standing", room.spot, room.facing, phase=room.phase, rng=prng)
        yield _with(room.base, objs, [truth])


def _sitting(room: _Room, n_frames: int) -> Iterator[Scene]:
    """Sitting on a chair put on a random spot, a new one every 5 frames."""
    for prng in _still_spots(room, n_frames, (1.2, 4.5)):
        objs = furniture.chair(room.spot, room.facing, style=str(prng.choice(["four_legs", "office"])))
        seat = furniture.chair_seat(room.spot, room.facing)
        p_objs, truth = make_person(0, room.body, "sitting", seat.position, seat.yaw, seat_height=seat.height, rng=prng)
        yield _with(room.base, objs + p_objs, [truth])


def _occluded(room: _Room, n_frames: int) -> Iterator[Scene]:
    """Standing behind an 80 cm cupboard, a new spot every 5 frames."""
    for prng in _still_spots(room, n_frames, (1.8, 4.5)):
        scene = _with(room.base, [], [])
        try:
            add_person_behind_cupboard(scene, prng, 0, room.cam_xy, room.cam_yaw, shape=room.body, distance=(1.8, 4.5),
                                       fov=math.radians(45))
        except InputError:
            room.spot = None
            continue
        if room.free is not None and not room.is_free(scene.people[-1].position[:2]):
            room.spot = None  # inside the real furniture: another spot
            continue
        yield scene


def _not_moving(room: _Room, n_frames: int) -> Iterator[Scene]:
    """One spot for all frames (a new one only when asked), the person swaying slightly."""
    for k in range(10 * n_frames):
        if room.spot is None:
            room.spot = room.free_spot()
            room.facing = float(room.rng.uniform(-math.pi, math.pi))
        yield PeopleTrack([Stander(0, room.body, room.spot, room.facing, sway=0.3)]).scene_at(room.base, 0.2 * k)


def _walking(room: _Room, n_frames: int) -> Iterator[Scene]:
    """The subject among a group of 1-5 people walking random paths in view."""
    rng = room.rng
    agents = [Walker(k, room.body if k == 0 else sample_body(rng),
                     _view_path(room),
                     float(rng.uniform(1.0, 1.6)), "walking", float(rng.uniform(0, 2)) if k else 0.0, "stay",
                     float(rng.random())) for k in range(int(rng.integers(1, 6)))]
    return _tracked(room, agents, n_frames)


def _running(room: _Room, n_frames: int) -> Iterator[Scene]:
    """The subject jogging a random path in view (2.5-3.5 m/s)."""
    rng = room.rng
    path = _view_path(room, 16)
    return _tracked(room, [Walker(0, room.body, path, float(rng.uniform(2.5, 3.5)), "running", 0.0, "leave",
                                  float(rng.random()))], n_frames)


def _tracked(room: _Room, agents: list[Walker], n_frames: int) -> Iterator[Scene]:
    """The moving cases' attempts: ``agents`` at random times, skipping the times nobody is in view."""
    track = PeopleTrack(agents)
    times = room.rng.uniform(0.0, min(a.end_time for a in agents), 40 * n_frames)
    for t in times:
        _, now = track.at(float(t))
        if any(_in_view(p.position[:2], room.cam_xy, room.cam_yaw) for p in now):  # else the paper's change detection skips it
            yield track.scene_at(room.base, float(t))


@dataclass(frozen=True)
class _Case:
    """How one Table 1 test case draws its frames and which of them it keeps."""

    scenes: Callable[[_Room, int], Iterator[Scene]]
    rooms: tuple[str, ...] = ("laboratory", "living_room")  # by subject, alternating
    max_visible: float | None = None  # frames showing more of the subject are not this case (another spot)
    subject_counts: bool = True  # frames in which the subject is not a person that counts are skipped (another spot)


_CASES: dict[str, _Case] = {
    "standing": _Case(_standing),
    "sitting": _Case(_sitting),
    "occluded": _Case(_occluded, max_visible=0.7),
    "not_moving": _Case(_not_moving),
    "walking": _Case(_walking, rooms=("entrance",), subject_counts=False),
    "running": _Case(_running),
}


#: Depth sensors of the Table 1 / Table 2 runs: the simulator's Kinect v1 (fitted to the real
#: clouds at 0.5-1.25 m) and a harsher, realistic one: the Kinect v1 noise of Nguyen et al. (2012)
#: (:data:`lsn.sim.camera.KINECT_V1_LITERATURE`: 1.9 mm at 1 m, 41 mm at 5 m, against 2.3 / 23 mm)
#: and the hardware's 7.5 cm projector offset, which leaves a shadow without depth beside every
#: foreground edge.
SENSORS: dict[str, DepthCameraConfig] = {
    "kinect_v1": KINECT_V1,
    "realistic": dataclasses.replace(KINECT_V1_LITERATURE, projector_baseline=0.075),
}
#: Why a person that counts was missed (:func:`miss_causes`), in the order they are tested.
MISS_CAUSES: tuple[str, ...] = ("little_in_sight", "merged", "classifier", "assembly")


@functools.lru_cache(maxsize=4)
def _background_room(name: str) -> tuple[Any, np.ndarray]:
    """The first real people-free cloud of a background scene and its free floor cells, once per process."""
    bg = _backgrounds(name)[0]
    return bg, free_positions(bg)


def miss_causes(detector: SurfaceNormalDetector, frame: Any, missed: list[int]) -> list[str]:
    """Why each of the people ``missed`` (person ids of ``frame``) was not detected: one of :data:`MISS_CAUSES`.

    From the detector's own segmentation and forest of the frame, per person:

    * ``little_in_sight``: fewer clusters that are mostly the person than a person needs
      (``assembly.min_clusters``), and most of its points are in such clusters or outside the ROI;
    * ``merged``: at least half of the person's points in the ROI lie in clusters that are mostly
      something else (furniture, the cupboard, a chair, another person, the real background);
    * ``classifier``: enough of its own clusters, too few of them called person (probability
      below the threshold or wider than ``max_cluster_width``);
    * ``assembly``: enough person clusters, but no detection within the match radius (chains
      broken across layers, the height or width checks, or the position more than 0.5 m off).
    """
    c = detector.config
    seg = detector.segment(frame.points, frame.pose)
    pid = np.asarray(frame.person_id).reshape(-1)[seg.index]
    cl = seg.labels[seg.voxels.inverse]
    ok = cl >= 0
    n = max(seg.n_clusters, 1)
    tot = np.bincount(cl[ok], minlength=n)
    prob = detector.classifier_.predict_proba(seg.features) if seg.n_clusters else np.zeros(0)
    called = prob >= c.decision.threshold
    if c.decision.max_cluster_width > 0 and seg.n_clusters:
        called &= seg.features[:, detector.feature_names_.index("width")] <= c.decision.max_cluster_width
    need = c.assembly.min_clusters
    out = []
    for person in missed:
        mine = ok & (pid == person)
        share = np.bincount(cl[mine], minlength=n) / np.maximum(tot, 1)
        own = share >= 0.5
        in_own = int(own[cl[mine]].sum())
        if mine.sum() and in_own < 0.5 * mine.sum():
            out.append("merged")
        elif own.sum() < need:
            out.append("little_in_sight")
        elif (own & called[:len(own)]).sum() < need:
            out.append("classifier")
        else:
            out.append("assembly")
    return out


def detection_case(case: str, subject: int, n_frames: int, seed: int, n_subjects: int = 10,
                   model: str = "", radius: float = 0.5, background: str = "", sensor: str = "kinect_v1"
                   ) -> dict[str, Any]:
    """One subject's ``n_frames`` frames of one Table 1 test case, detected by the shipped model.

    Cases (a still robot camera in a room corner, 1.0-1.4 m high):

    * standing: laboratory or living room (alternating subjects), a new random spot and facing every 5 frames;
    * sitting: on a chair put on a random free spot, a new one every 5 frames;
    * occluded: standing behind an 80 cm cupboard (:func:`lsn.sim.occlusion.add_person_behind_cupboard`),
      a new spot every 5 frames; only frames with >= 30 % of the body hidden count;
    * not_moving: one spot for all frames, the person swaying slightly;
    * walking: the building entrance, the subject among a group of 1-5 people walking random paths;
    * running: the subject jogging random paths (2.5-3.5 m/s), frames at random times.

    With ``background`` (a scene of :data:`lsn.studies.rgbd_composite.SPLITS`, e.g. "office") the
    room is that real people-free Kinect cloud instead (its first file): its camera, its free
    floor cells for every spot and path, the simulated people (chairs, cupboards) rendered into
    it by a per-pixel z-buffer (:func:`lsn.sim.composite.composite`). ``sensor`` names the
    simulated depth sensor (:data:`SENSORS`).

    A person counts when >= 30 % of the body is in sight, 0.7-4.8 m away; detections within
    ``radius`` m of a person that does not count are neither hits nor false positives. Each miss
    is put down to one of :data:`MISS_CAUSES` (:func:`miss_causes`), counted in ``miss_<cause>``.
    """
    if case not in CASES:
        raise InputError(f"case must be one of {CASES}, got {case!r}")
    if sensor not in SENSORS:
        raise InputError(f"sensor must be one of {tuple(SENSORS)}, got {sensor!r}")
    spec = _CASES[case]
    detector = _fitted_detector(model)
    body = subjects(n_subjects, seed)[subject]
    rng = np.random.default_rng([seed, CASES.index(case), subject])
    camera = DepthCamera(SENSORS[sensor])
    if background:
        bg, free = _background_room(background)
        env = f"{background}:{bg.name}"
        pose = bg.pose
        cam_xy = pose[:2, 3].copy()
        cam_yaw = math.atan2(pose[1, 2], pose[0, 2])  # the optical axis on the floor
        lo, hi = free.min(axis=0) - 1.0, free.max(axis=0) + 1.0
        base = Scene(kind=f"composite:{bg.name}", bounds_min=np.array([*np.minimum(lo, cam_xy - 0.5), 0.0]),
                     bounds_max=np.array([*np.maximum(hi, cam_xy + 0.5), 2.6]))
        room = _Room(body, rng, base, pose, cam_xy, cam_yaw, [], background=bg, free=free)
    else:
        env = spec.rooms[subject % len(spec.rooms)]
        base = make_scene(f"{env}_empty", rng, ceiling=False)
        pose, cam_xy, cam_yaw = _corner_camera(rng, base)
        room = _Room(body, rng, base, pose, cam_xy, cam_yaw, free_floor_obstacles(base))
    tp = fn = fp = used = 0
    causes = dict.fromkeys(MISS_CAUSES, 0)
    hidden: list[float] = []
    people_per_frame: list[int] = []
    for scene in spec.scenes(room, n_frames):
        if room.background is None:
            frame = camera.render(scene, pose, rng, visibility=True)
        else:
            frame = composite(room.background, scene, rng, camera=camera, visibility=True)
        if spec.max_visible is not None:
            v = frame.visible_fraction.get(0, 0.0)
            if v > spec.max_visible:  # too little hidden: not this test case; another spot
                room.spot = None
                continue
            hidden.append(1.0 - v)
        truths, dont = split_truth(camera, frame, 0.3)
        if spec.subject_counts and not np.any(np.all(np.isclose(truths, frame.people[0].position[:2]), axis=1)):
            room.spot = None  # the subject is out of sight (the paper's change detection skips such frames): move on
            continue
        if not len(truths):
            continue
        sample = EvalSample(frame, truths, dont)
        a, b, c = score(detector, sample, radius)
        if b:
            for why in miss_causes(detector, frame, _missed(detector, sample, radius)):
                causes[why] += 1
        tp, fn, fp, used = tp + a, fn + b, fp + c, used + 1
        people_per_frame.append(len(truths))
        if used == n_frames:
            break
    return {"case": case, "subject": subject, "environment": env, "frames": used, "people": tp + fn,
            "detected": tp, "missed": fn, "false_positives": fp,
            "mean_hidden": float(np.mean(hidden)) if hidden else float("nan"),
            "max_people_in_frame": int(max(people_per_frame, default=0)),
            **{f"miss_{k}": v for k, v in causes.items()}}


def _missed(detector: SurfaceNormalDetector, sample: EvalSample, radius: float) -> list[int]:
    """Person ids of the people that count in ``sample`` and that :func:`score` left unmatched."""
    dets = detector.detect(sample.frame.points, pose=sample.frame.pose)
    pos = np.array([d.floor_position[:2] for d in dets]).reshape(-1, 2)
    truths = sample.truths.reshape(-1, 2)
    ids = []
    for j in match_positions(pos, truths, radius).unmatched_truths:
        d = [float(np.linalg.norm(p.position[:2] - truths[j])) for p in sample.frame.people]
        ids.append(sample.frame.people[int(np.argmin(d))].person_id)
    return ids


# ----------------------------------------------------------------------------- Objective 3: Table 2


def fuse_detections(points: np.ndarray, radius: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Detections (n, 2) from many frames in the world frame, fused: a greedy running-mean clustering.

    Returns
    -------
    centres : ndarray of shape (k, 2)
    counts : ndarray of shape (k,) int
        Detections fused into each centre.
    """
    centres: list[np.ndarray] = []
    counts: list[int] = []
    for p in np.asarray(points, dtype=np.float64).reshape(-1, 2):
        if centres:
            d = np.linalg.norm(np.array(centres) - p, axis=1)
            j = int(np.argmin(d))
            if d[j] <= radius:
                counts[j] += 1
                centres[j] = centres[j] + (p - centres[j]) / counts[j]
                continue
        centres.append(p.copy())
        counts.append(1)
    return np.array(centres).reshape(-1, 2), np.array(counts, dtype=np.int64)


def search_run(run: int, seed: int, frame_step: float = 0.6, min_hits: int = 2, radius: float = 0.6,
               camera_height: float = 1.15, model: str = "", sensor: str = "kinect_v1") -> dict[str, Any]:
    """One run of the search scenario in a simulated apartment (:func:`lsn.sim.rooms.make_apartment`).

    Five people (three standing, two sitting); the robot visits the rooms' viewpoints in a random
    order along :func:`lsn.sim.rooms.apartment_route`, sweeping left and right at each viewpoint
    (:class:`lsn.sim.motion.SensorPath`), a frame every ``frame_step`` s at ``camera_height`` m. Detections
    are fused in the world frame (:func:`fuse_detections`); a fused detection seen in at least
    ``min_hits`` frames is a found person; found people are matched to the truth by Hungarian
    assignment within ``radius`` m (a person found more than once counts once: extra fused
    detections near a person are neither TP nor FP). ``sensor`` names the depth sensor (:data:`SENSORS`).
    """
    if sensor not in SENSORS:
        raise InputError(f"sensor must be one of {tuple(SENSORS)}, got {sensor!r}")
    detector = _fitted_detector(model)
    rng = np.random.default_rng([seed, run])
    scene, views = make_apartment(rng, n_people=5, n_sitting=2, ceiling=False)
    order = [str(r) for r in rng.permutation(sorted(views))]
    route = apartment_route(scene, views, order)
    stops = [int(np.argmin(np.linalg.norm(route - views[r][:2], axis=1))) for r in order]
    path = SensorPath(route, speed=0.5, height=camera_height, look_around=tuple(sorted(set(stops))),
                      start_yaw=float(views[order[0]][2]))
    camera = DepthCamera(SENSORS[sensor])
    caster = RayCaster(scene)
    found: list[np.ndarray] = []
    n_frames = 0
    for t in path.times(1.0 / frame_step):
        x, y, yaw = path.pose2d(float(t))
        pose = robot_camera_pose(float(x), float(y), float(yaw), height=camera_height, tilt=math.radians(10))
        frame = camera.render(caster, pose, rng, visibility=False, reuse_static=False)
        n_frames += 1
        if np.count_nonzero(np.isfinite(frame.points).all(axis=-1)) < MIN_POINTS:
            continue  # nothing in range (a wall right in front, all of it lost to noise and shadows): no detection
        for d in detector.detect(frame.points, pose=frame.pose):
            found.append(d.floor_position[:2])
    centres, counts = fuse_detections(np.array(found).reshape(-1, 2), 0.5)
    people = centres[counts >= min_hits]
    truth = np.array([p.position[:2] for p in scene.people])
    sitting = np.array([p.pose == "sitting" for p in scene.people])
    m = match_positions(people, truth, radius)
    matched_truth = np.zeros(len(truth), bool)
    for _, j in m.pairs:
        matched_truth[j] = True
    # unmatched fused detections near a person already found: a person found more than once, counted once
    extra = people[m.unmatched_detections]
    if len(extra):
        near = np.min(np.linalg.norm(extra[:, None] - truth[None], axis=2), axis=1) <= radius
        fp = int((~near).sum())
        dup = int(near.sum())
    else:
        fp = dup = 0
    return {"run": run, "order": " ".join(order), "frames": n_frames, "route_length_m": float(
        np.sum(np.linalg.norm(np.diff(route, axis=0), axis=1))),
        "tp_standing": int((matched_truth & ~sitting).sum()), "tp_sitting": int((matched_truth & sitting).sum()),
        "fn_standing": int((~matched_truth & ~sitting).sum()),
        "fn_sitting": int((~matched_truth & sitting).sum()), "fp": fp, "duplicates": dup,
        "n_standing": int((~sitting).sum()), "n_sitting": int(sitting.sum()),
        "raw_detections": int(len(found))}


# ----------------------------------------------------------------------------- Objective 4: classifiers


def training_features(n_frames: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Clusters of the detector's own kind of simulated training frames (:mod:`lsn.studies.rgbd_training`).

    About ``n_frames`` frames, a third each of furnished people-free rooms, people-free
    lsn.sim.rooms rooms and people-only rooms, plus the training default's desk-clutter
    placement frames (offices and labs seen from robot, tripod and elevated cameras), drawn
    from ``seed`` (use one the shipped model was not trained on). Frames where the camera
    saw nothing are skipped. Features with the additional statistical features (the base
    descriptor is their first columns); unambiguous clusters only, as in training.

    Returns
    -------
    x : ndarray (n, f) float32
    y : ndarray (n,) in {0, 1}
    groups : ndarray (n,) int, the frame of each cluster
    """
    n3 = max(1, n_frames // 3)
    cfg = TrainingConfig(n_negative_frames=n3, n_room_negative_frames=n3, n_positive_frames=n3, seed=seed)
    det = _detector(extra=True)
    xs, ys, gs = [], [], []
    for k, (kind, fr) in enumerate(simulate_frames(cfg)):
        if not saw_something(fr):  # the camera saw nothing: no cluster, and segment refuses the frame
            continue
        seg = det.segment(fr.points, fr.pose)
        y = det.cluster_labels(seg, fr.person_id)
        if kind == "negative":
            y = np.where(y >= 0, 0, -1)
        use = y >= 0
        xs.append(seg.features[use].astype(np.float32))
        ys.append(y[use])
        gs.append(np.full(int(use.sum()), k))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(gs)


def base_columns() -> tuple[int, ...]:
    """Columns of the paper's base descriptor (normal histograms, width, depth) in the extra layout."""
    base = feature_names(FeatureConfig(extra=False))
    full = feature_names(FeatureConfig(extra=True))
    if full[:len(base)] != base:
        raise InputError("the extended feature layout does not start with the base descriptor")
    return tuple(range(len(base)))


def compare_classifiers(name: str, x: np.ndarray, y: np.ndarray, groups: np.ndarray, folds: int, seed: int,
                        classifier: str, columns: tuple[int, ...] | None, neg_ratio: float) -> list[dict[str, Any]]:
    """One classifier on one data set: :func:`cv_error` rows tagged with the data set and classifier."""
    rows = cv_error(x, y, groups, folds, seed, classifier=classifier, neg_ratio=neg_ratio, columns=columns)
    for r in rows:
        r.update({"dataset": name, "classifier": classifier, "features": "base" if columns is not None else "base+extra"})
    return rows
