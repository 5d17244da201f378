"""Composite evaluation: simulated people in the real people-free Kinect clouds of ``../shared``.

The frames keep the real clutter and the real sensor's missing data of a background
(:mod:`lsn.sim.composite`) and add simulated people with the simulated Kinect's noise, merged
per pixel by depth. The categories are those of :mod:`lsn.studies.rgbd_evaluation`:

* ``standing``: 1-3 standing or walking people on free real floor, at least 0.7 m apart;
* ``sitting``: 1-2 people on simulated chairs (four-legged, office, stool) on free real floor;
* ``occluded``: one standing person behind a simulated 80 cm cupboard between them and the camera.

A person counts as in the simulated study (:func:`lsn.studies.rgbd_evaluation.split_truth`: at
least 30 % of the body in sight, the real background's occlusion included, and 0.7-4.8 m away).

The shared backgrounds (``rgbd/pcl`` of the data folder) are four real people-free clouds of two
scenes: ``office1.pcd`` (an office, camera 1.36 m high and nearly level, free floor 3.1-4.8 m
away) and three frames of one desk scene (``frame_20121214T*.pcd``: a camera 0.71 m above the
floor, pitched 46 deg down, free floor only 0.9-1.8 m away, so a standing person is seen from
the knees down at most). :data:`SPLITS` names them: a model trained on composites of one scene
is judged on the other one.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from lsn.data import data_path
from lsn.errors import InputError
from lsn.io.frames import RGBDFrame
from lsn.sim import furniture
from lsn.sim.camera import DepthCamera
from lsn.sim.composite import Background, composite, free_positions, load_background
from lsn.sim.geometry import rot_x, rot_y
from lsn.sim.occlusion import cupboard_between
from lsn.sim.people import make_person, random_pose_kwargs, sample_body
from lsn.sim.scene import Scene
from lsn.studies.rgbd_evaluation import CATEGORIES, EvalSample, evaluate, split_truth, sum_rates

log = logging.getLogger(__name__)

#: The two real scenes of ``rgbd/pcl``: file-name patterns.
SPLITS: dict[str, tuple[str, ...]] = {
    "office": ("office1.pcd",),
    "desk": ("frame_20121214T1422*.pcd",),
}


def background_files(names: Sequence[str] = ("office", "desk"), folder: str | Path | None = None) -> list[Path]:
    """The real people-free clouds of the named scenes of :data:`SPLITS` (or file paths), sorted.

    ``folder`` defaults to ``rgbd/pcl`` of the data folder (:func:`lsn.data.data_dir`).
    """

    base = Path(folder) if folder is not None else data_path("rgbd", "pcl")
    out: list[Path] = []
    for name in names:
        if name in SPLITS:
            found = sorted(f for pat in SPLITS[name] for f in base.glob(pat))
            if not found:
                raise InputError(f"background scene {name!r}: no {SPLITS[name]} in {base}")
            out += found
        else:
            p = Path(name)
            if not p.is_file():
                raise InputError(f"background {name!r}: neither a scene of {tuple(SPLITS)} nor a file")
            out.append(p)
    return out


def load_backgrounds(names: Sequence[str] = ("office", "desk"), folder: str | Path | None = None) -> list[Background]:
    """:func:`background_files`, each read and its floor estimated once."""
    return [load_background(f) for f in background_files(names, folder)]


def _spot(rng: np.random.Generator, free: np.ndarray, taken: list[np.ndarray], gap: float) -> np.ndarray | None:
    for _ in range(40):
        xy = free[int(rng.integers(len(free)))] + rng.uniform(-0.05, 0.05, 2)
        if all(np.linalg.norm(xy - t) >= gap for t in taken):
            return xy
    return None


def composite_scene(background: Background, category: str, rng: np.random.Generator,
                    free: np.ndarray | None = None) -> Scene | None:
    """The simulated objects of one composite frame of ``category`` on ``background``'s free floor.

    Returns None when they do not fit (no free floor, or no room for the cupboard).
    """
    if category not in CATEGORIES:
        raise InputError(f"category must be one of {CATEGORIES}, got {category!r}")

    free = free_positions(background) if free is None else free
    if len(free) == 0:
        return None
    cam = background.pose[:2, 3]
    scene = Scene(kind=f"composite:{background.name}")
    n = int(rng.integers(1, 4)) if category == "standing" else int(rng.integers(1, 3)) if category == "sitting" else 1
    taken: list[np.ndarray] = []
    for pid in range(n):
        xy = _spot(rng, free, taken, 0.7 if category != "sitting" else 0.9)
        if xy is None:
            break
        taken.append(xy)
        to_cam = math.atan2(cam[1] - xy[1], cam[0] - xy[0])
        body = sample_body(rng)
        if category == "sitting":
            facing = to_cam + float(rng.uniform(-2.0, 2.0))
            style = str(rng.choice(["four_legs", "office", "stool"]))
            for o in furniture.chair(xy, facing, style=style, name=f"chair{pid}"):
                scene.add(o)
            seat = furniture.chair_seat(xy, facing, style=style)
            objs, truth = make_person(pid, body, "sitting", seat.position, seat.yaw, seat_height=seat.height, rng=rng)
        else:
            pose = "standing" if category == "occluded" else str(rng.choice(["standing", "walking"]))
            facing = float(rng.uniform(-math.pi, math.pi)) if category == "standing" else to_cam + float(rng.normal(0, 0.5))
            kw = random_pose_kwargs(pose, rng)
            if category == "occluded":
                kw.pop("arms", None)
            objs, truth = make_person(pid, body, pose, xy, facing, **kw)
        scene.add_person(objs, truth)
        if category == "occluded":
            try:
                for o in cupboard_between(truth, cam, height=0.8):
                    scene.add(o)
            except InputError:
                return None
    return scene if scene.people else None


def composite_frames(backgrounds: Sequence[Background], category: str, n_frames: int, seed: int = 3000, *,
                     min_visible: float = 0.3, max_tries: int = 20) -> Iterator[EvalSample]:
    """Composite frames of ``category`` on the ``backgrounds`` (drawn at random), with the people that count.

    A seed fixes them. Frames whose people all fail to count are drawn again; after ``max_tries``
    such draws in a row the backgrounds are given up (the desk scene, whose camera sees the floor
    only 0.9-1.8 m away, shows no person that counts) and fewer frames come.
    """
    if not backgrounds:
        raise InputError("composite_frames: no backgrounds")
    rng = np.random.default_rng(seed)
    camera = DepthCamera()
    free = {id(b): free_positions(b) for b in backgrounds}
    made = misses = 0
    while made < n_frames:
        bg = backgrounds[int(rng.integers(len(backgrounds)))]
        scene = composite_scene(bg, category, rng, free[id(bg)])
        frame = composite(bg, scene, rng, camera=camera) if scene is not None else None
        truths, dont = split_truth(camera, frame, min_visible) if frame is not None else (np.zeros((0, 2)), None)
        if not len(truths):
            misses += 1
            if misses >= max_tries:
                log.warning("composite_frames: only %d of %d %s frames: the people do not fit in view", made, n_frames, category)
                return
            continue
        made, misses = made + 1, 0
        yield EvalSample(frame, truths, dont)


def empty_frames(backgrounds: Sequence[Background]) -> list[EvalSample]:
    """The backgrounds themselves, nobody in them: every detection is a false positive."""
    return jittered_empty_frames(backgrounds, 1, tilt_deg=0.0, height=0.0, shift=0.0)


def jittered_empty_frames(backgrounds: Sequence[Background], n_poses: int, *, tilt_deg: float = 0.3,
                          height: float = 0.01, shift: float = 0.03, stride: int = 1, offset: int = 0,
                          seed: int = 0) -> list[EvalSample]:
    """The backgrounds with nobody in them, each seen ``n_poses`` times with its floor pose perturbed and at
    a coarser resolution: how stable the detector's "nobody here" is.

    The floor a user's frame gets is never exactly the one found once here: a fit over other points tilts it
    by tenths of a degree and moves it by millimetres, and where the sensor stands decides the phase of the
    3 cm voxel grid. Each pose is the background's with a rotation about the floor's x and y axes of
    N(0, ``tilt_deg``) deg, a height change of N(0, ``height``) m and a horizontal shift of U(0, ``shift``)
    m in x and y (the grid's phase; the floor stays a floor). ``stride`` keeps every stride-th row and column
    of the organised cloud from row and column ``offset`` (a camera of lower resolution: 2 gives 320x240
    from 640x480), the intrinsics scaled to match. ``n_poses = 1`` with every perturbation 0 is
    :func:`empty_frames`.
    """
    if n_poses < 1 or stride < 1 or not 0 <= offset < stride:
        raise InputError(f"jittered_empty_frames needs n_poses >= 1, stride >= 1, 0 <= offset < stride; got "
                         f"{n_poses}, {stride}, {offset}")
    if min(tilt_deg, height, shift) < 0:
        raise InputError("jittered_empty_frames: the perturbations must be >= 0")
    rng = np.random.default_rng([seed, 17])
    out = []
    for b in backgrounds:
        pts = b.points[offset::stride, offset::stride]
        k = b.intrinsics
        intr = dataclasses.replace(k, width=pts.shape[1], height=pts.shape[0], fx=k.fx / stride, fy=k.fy / stride,
                                   cx=(k.cx - offset) / stride, cy=(k.cy - offset) / stride)
        ids = np.full(pts.shape[:2], -1, dtype=np.int32)
        for _ in range(n_poses):
            ax, ay = np.radians(rng.normal(0.0, tilt_deg, 2)) if tilt_deg > 0 else (0.0, 0.0)
            jitter = np.eye(4)
            jitter[:3, :3] = rot_y(ay) @ rot_x(ax)
            jitter[:3, 3] = [rng.uniform(0.0, shift) if shift > 0 else 0.0, rng.uniform(0.0, shift) if shift > 0 else 0.0,
                             rng.normal(0.0, height) if height > 0 else 0.0]
            frame = RGBDFrame(np.ascontiguousarray(pts), jitter @ b.pose, ids, intrinsics=intr)
            out.append(EvalSample(frame, np.zeros((0, 2)), np.zeros((0, 2))))
    return out


def evaluate_composite(detector, scenes: dict[str, Sequence[Background]], n_frames: int, seed: int = 3000, *,
                       categories: Sequence[str] = CATEGORIES, floor: str = "known") -> dict:
    """Detection rates and false positives per frame of ``detector`` (a SurfaceNormalDetector) on composite frames.

    Parameters
    ----------
    scenes : dict of str to sequence of Background
        Background scenes by name (e.g. ``{"office": [...], "desk": [...]}``); each is scored on its own.
    n_frames : int
        Frames per category and scene (fewer where people rarely fit in view: ``frames`` says how many).
    seed : int
        ``seed + 100 k + 10 j`` for the k-th category on the j-th scene.
    floor : {"known", "auto"}
        The background's own camera pose, or the floor found in each composite frame
        (:data:`lsn.studies.rgbd_evaluation.FLOORS`).

    Returns
    -------
    dict
        ``{category: {scene: rates, ..., "all": rates}}`` (rates as :func:`lsn.studies.rgbd_evaluation.evaluate`),
        and ``"empty"``: the backgrounds with nobody added, every detection a false positive.
    """

    out: dict = {"backgrounds": {name: [b.name for b in bgs] for name, bgs in scenes.items()}}
    for k, cat in enumerate(categories):
        res: dict = {}
        for j, (name, bgs) in enumerate(scenes.items()):
            res[name] = evaluate(detector, list(composite_frames(bgs, cat, n_frames, seed=seed + 100 * k + 10 * j)),
                                 floor=floor)
        res["all"] = sum_rates(list(res.values()))
        out[cat] = res
    out["empty"] = evaluate(detector, empty_frames([b for bgs in scenes.values() for b in bgs]), floor=floor)
    return out




__all__ = ["SPLITS", "background_files", "composite_frames", "composite_scene", "empty_frames", "evaluate_composite",
           "jittered_empty_frames", "load_backgrounds"]
