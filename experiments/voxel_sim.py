"""The voxel CNN detector in simulation: six ceiling Kinect v2 over a furnished 8 x 8 m laboratory.

Two studies, with the simulator of :mod:`lsn.sim` and the shipped model
(lsn/models/voxel_default, trained on the real images and the candidates of 600 other simulated rooms,
:mod:`lsn.studies.voxel_training`; ``--model`` scores another):

* accuracy (paper section 3.2): people standing still at random free positions; the
  mean absolute x / y error of the reported position (centre of the cluster box)
  against the true position (paper: 0.037 m; target <= 0.04 m) and the measured height
  (top of the box) of standing people against the truth (paper: within 0.06 m);
* detection (paper section 3.3.1): a sequence with 0-4 people (four at once for a third of
  it) walking random paths,
  appearing and disappearing (entering / leaving), one carrying a box, one standing
  beside furniture; recall, precision and F1 (paper: 76.9 %, 99.9 %, 0.87), matching
  detections to people one to one within 0.5 m on the floor. Every missed person is
  put down to the segmentation (no candidate cluster holds most of the person's voxels
  with most of its own voxels the person's) or to the classifier (such a candidate
  exists but a view was not classified Human). False positives are put down to the object
  class most of their voxels come from. The sequence is scored twice: with the shipped
  model and with that model fine-tuned on candidates of 12 other
  simulated lab layouts (the paper likewise re-trained with images of the new site); and,
  beyond the paper, with the shipped model after removing the static background learnt
  from one frame of the empty lab.

Writes results/voxel_sim/ (or --out): results.json, config.json.

    python experiments/voxel_sim.py            # the full study (about 3 min on an idle 2-core CPU)
    python experiments/voxel_sim.py --quick    # 1 + 2 frames (the test)
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
import time
from pathlib import Path

import numpy as np

from lsn import __version__
from lsn.config import to_dict
from lsn.data import data_path
from lsn.errors import InputError
from lsn.eval import DetectionCounts, match_positions
from lsn.sim.camera import KINECT_V2, DepthSensorRig, camera_pose_looking_at
from lsn.sim.motion import PeopleTrack, Stander, Walker, free_floor_obstacles, random_path
from lsn.sim.people import sample_body
from lsn.sim.rooms import make_scene
from lsn.sim.scene import ObjectClass, Scene
from lsn.studies.voxel_training import cluster_keys, holds_person, label_candidates, person_keys, room_detector_config
from lsn.voxel.cnn import VoxelImageClassifier
from lsn.voxel.detector import DEFAULT_MODEL, VoxelCnnDetector, VoxelDetectorConfig
from lsn.voxel.merge import MergeConfig, voxel_keys
from lsn.voxel.training import list_names, read_labelled_images, split_indices

logger = logging.getLogger("voxel_sim")
MATCH_RADIUS = 0.5


def ceiling_poses(scene: Scene, n: int = 6, ring: float = 0.45, aim: float = 0.12) -> list[np.ndarray]:
    """``n`` sensors just under the ceiling on a ring round the room centre, tilted to look across it."""
    lo, hi = scene.bounds_min, scene.bounds_max
    c = 0.5 * (lo + hi)
    half = 0.5 * float(min(hi[0] - lo[0], hi[1] - lo[1]))
    top = float(hi[2]) - 0.1
    poses = []
    for k in range(n):
        a = 2 * np.pi * k / n
        u = np.array([np.cos(a), np.sin(a)])
        eye = np.r_[c[:2] + 2 * ring * half * u, top]
        tgt = np.r_[c[:2] - 2 * aim * half * u, 0.0]
        poses.append(camera_pose_looking_at(eye, tgt))
    return poses


def detector_config(scene: Scene) -> VoxelDetectorConfig:
    """The detector's volume of interest: the room inside its walls, 0.08-2.5 m above the floor."""
    return room_detector_config(scene.bounds_min, scene.bounds_max)


def _class_keys(frame, merge: MergeConfig) -> dict[str, np.ndarray]:
    """Voxel keys of the points of every object class in the frame."""
    classes = np.unique(np.concatenate([np.unique(f.object_class) for f in frame.frames]))
    out = {}
    for c in classes:
        if c < 0:
            continue
        keys, _ = voxel_keys([f.points[f.object_class == c] for f in frame.frames], [f.pose for f in frame.frames], merge)
        if len(keys):
            out[ObjectClass(int(c)).name] = np.unique(keys)
    return out


def score_frame(det: VoxelCnnDetector, frame, counts: DetectionCounts, failures: dict, errors: list,
                false_positives: dict | None = None) -> dict:
    """Detect in one simulated frame, match to the truth, and attribute every miss."""
    cfg = det.config
    res = det.analyse(frame.points, frame.poses)
    truths = [p for p in frame.people]
    tru_xy = np.array([p.position[:2] for p in truths]) if truths else np.zeros((0, 2))
    det_xy = np.array([d.position[:2] for d in res.detections]) if res.detections else np.zeros((0, 2))
    m = match_positions(det_xy, tru_xy, MATCH_RADIUS)
    counts.add(m.n_true_positives, m.n_false_positives, m.n_false_negatives)
    shape = res.cloud.shape
    cand_keys = [cluster_keys(res.clusters[i], shape) for i in res.candidates]
    all_keys = {i: cluster_keys(c, shape) for i, c in enumerate(res.clusters)}
    for di, ti in m.pairs:
        d, p = res.detections[di], truths[ti]
        errors.append({"dx": float(d.position[0] - p.position[0]), "dy": float(d.position[1] - p.position[1]),
                       "height": float(d.height), "true_height": float(p.height), "pose": p.pose})
    if false_positives is not None and len(m.unmatched_detections):
        by_class = _class_keys(frame, cfg.merge)
        for di in m.unmatched_detections:
            ck = cluster_keys(res.clusters[res.detected[di]], shape)
            share = {k: len(np.intersect1d(ck, v, assume_unique=True)) for k, v in by_class.items()}
            top = max(share, key=share.get) if share else "unknown"
            false_positives[top] = false_positives.get(top, 0) + 1
    for ti in m.unmatched_truths:
        p = truths[ti]
        pk = person_keys(frame, cfg.merge, p.person_id)
        if len(pk) == 0:
            failures["segmentation: not seen"] += 1
            continue
        segmented = any(holds_person(pk, ck) for ck in cand_keys)
        if segmented:
            failures["classifier: candidate not classified Human"] += 1
            continue
        # Why no candidate: the cluster holding most of the person was gated out, or merged / split.
        best = max(all_keys.values(), key=lambda ck: len(np.intersect1d(pk, ck, assume_unique=True)), default=None)
        share = 0.0 if best is None else len(np.intersect1d(pk, best, assume_unique=True)) / len(best)
        if best is not None and share < 0.5:
            failures["segmentation: merged with another object or person"] += 1
        else:
            failures["segmentation: cluster failed the gates (partial, split, small)"] += 1
    return {"t": frame.stamp, "n_people": len(truths), "n_detections": len(res.detections),
            "tp": m.n_true_positives, "fp": m.n_false_positives, "fn": m.n_false_negatives,
            "seconds": res.seconds}


def _free_spot(rng: np.random.Generator, scene: Scene, taken: list[np.ndarray], gap: float) -> np.ndarray:
    for _ in range(500):
        try:
            p = random_path(rng, scene, 2, min_leg=0.1)[0]
        except InputError:  # no second waypoint found this time: draw again
            continue
        if all(np.linalg.norm(p - q) >= gap for q in taken):
            return p
    raise RuntimeError("no free floor spot found")


def accuracy_study(det: VoxelCnnDetector, base: Scene, rig: DepthSensorRig, n_frames: int, rng) -> dict:
    counts = DetectionCounts()
    failures: dict = _failure_dict()
    errors: list = []
    for k in range(n_frames):
        taken: list[np.ndarray] = []
        agents = []
        for j in range(2):
            pos = _free_spot(rng, base, taken, 1.5)
            taken.append(pos)
            agents.append(Stander(j, sample_body(rng), pos, float(rng.uniform(0, 2 * np.pi)), "standing", arms="down"))
        frame = rig.render(PeopleTrack(agents).scene_at(base, 0.0), rng, stamp=float(k))
        score_frame(det, frame, counts, failures, errors)
    dx = np.array([e["dx"] for e in errors])
    dy = np.array([e["dy"] for e in errors])
    dh = np.array([e["height"] - e["true_height"] for e in errors])
    return {
        "frames": n_frames, "people": 2 * n_frames, "detected": len(errors), "counts": counts.as_dict(),
        "mean_abs_error_x": float(np.mean(np.abs(dx))) if len(dx) else None,
        "mean_abs_error_y": float(np.mean(np.abs(dy))) if len(dy) else None,
        "mean_abs_error_xy_axes": float(np.mean(np.abs(np.r_[dx, dy]))) if len(dx) else None,
        "mean_error_x": float(np.mean(dx)) if len(dx) else None,
        "mean_error_y": float(np.mean(dy)) if len(dy) else None,
        "height_error_mean": float(np.mean(dh)) if len(dh) else None,
        "height_error_std": float(np.std(dh)) if len(dh) else None,
        "height_abs_error_max": float(np.max(np.abs(dh))) if len(dh) else None,
        "failures": failures,
        "samples": errors,
    }


def _failure_dict() -> dict:
    return {"segmentation: not seen": 0, "segmentation: merged with another object or person": 0,
            "segmentation: cluster failed the gates (partial, split, small)": 0,
            "classifier: candidate not classified Human": 0}


def _long_path(rng: np.random.Generator, scene: Scene, n: int) -> np.ndarray:
    """A random free path of ``n`` waypoints, or fewer where the floor is too crowded for ``n``."""
    for k in range(n, 1, -1):
        for _ in range(5):
            try:
                return random_path(rng, scene, k)
            except InputError:
                continue
    raise InputError("no free path of two waypoints found")


def _timed_path(rng: np.random.Generator, base: Scene, seconds: float, speed: float) -> np.ndarray:
    """A random free path cut to ``seconds`` of walking at ``speed`` (shorter where the floor allows no more)."""
    path = _long_path(rng, base, 16)
    legs = np.linalg.norm(np.diff(path, axis=0), axis=1)
    want = seconds * speed
    done = np.r_[0.0, np.cumsum(legs)]
    if done[-1] <= want:
        return path
    k = int(np.searchsorted(done, want))  # the leg (k-1 -> k) on which the time runs out
    f = (want - done[k - 1]) / legs[k - 1]
    return np.vstack([path[:k], path[k - 1] + f * (path[k] - path[k - 1])])


def sequence_agents(base: Scene, rng: np.random.Generator, duration: float) -> list:
    """Five walkers entering and leaving in staggered time windows (one carrying a box) and one person beside furniture.

    The windows (fractions of ``duration``; a walker leaves earlier when its path ends
    sooner) make the count rise from 0 to 4, hold 4 for about a quarter of the sequence,
    and fall back to 0: walkers 0-3 in 0.03-0.48, 0.08-0.53, 0.18-0.63, 0.28-0.73, the
    stander 0.5-0.9 and walker 5 in 0.55-0.95.
    """
    agents: list = []
    windows = {0: (0.03, 0.48), 1: (0.08, 0.53), 2: (0.18, 0.63), 3: (0.28, 0.73), 5: (0.55, 0.95)}
    for j, (a, b) in windows.items():
        pose = "carrying" if j == 1 else "walking"
        speed = 1.1 if pose == "carrying" else float(rng.uniform(1.0, 1.5))
        path = _timed_path(rng, base, (b - a) * duration, speed)
        agents.append(Walker(j, sample_body(rng), path, speed, pose, a * duration, "leave", float(rng.random())))
    # A person standing close to a piece of furniture for the middle of the sequence.
    lo, hi = max(free_floor_obstacles(base), key=lambda r: float(np.prod(r[1] - r[0])))
    spot = np.array([hi[0] + 0.25, 0.5 * (lo[1] + hi[1])])
    if not (base.bounds_min[0] + 0.4 < spot[0] < base.bounds_max[0] - 0.4):
        spot = np.array([lo[0] - 0.25, 0.5 * (lo[1] + hi[1])])
    agents.append(Stander(4, sample_body(rng), spot, 0.0, "standing", arms="down",
                          start_time=0.5 * duration, end_time=0.9 * duration))
    return agents


def sequence_study(det: VoxelCnnDetector, base: Scene, rig: DepthSensorRig, n_frames: int, step: float, rng) -> dict:
    duration = n_frames * step
    track = PeopleTrack(sequence_agents(base, rng, duration))
    counts = DetectionCounts()
    failures = _failure_dict()
    errors: list = []
    false_positives: dict = {}
    per_frame = []
    for k in range(n_frames):
        t = k * step
        frame = rig.render(track.scene_at(base, t), rng, stamp=t)
        per_frame.append(score_frame(det, frame, counts, failures, errors, false_positives))
        logger.info("frame %d/%d: %s", k + 1, n_frames, counts.as_dict())
    hist = np.bincount([f["n_people"] for f in per_frame], minlength=6).tolist()
    return {"frames": n_frames, "step_s": step, "frames_by_people": hist, "counts": counts.as_dict(),
            "failures": failures, "false_positives_by_object_class": false_positives, "per_frame": per_frame}


def lab_training_images(n_layouts: int, seed: int) -> tuple[list, list, dict]:
    """Flattened candidates of other lab layouts (seeds never used for testing), labelled from the simulator's truth.

    Each layout gives one empty frame (every candidate is NotHuman: door frames, shelves,
    workbenches) and one frame with three people standing or walking (a candidate is Human
    when most of its voxels are one person's and it holds most of that person's voxels).
    """
    images, labels = [], []
    stats = {"layouts": n_layouts, "human": 0, "not_human": 0}
    for k in range(n_layouts):
        rng = np.random.default_rng(seed + k)
        base = make_scene("laboratory_empty", rng, size=(8.0, 8.0))
        rig = DepthSensorRig(ceiling_poses(base), KINECT_V2)
        cfg = detector_config(base)
        agents = []
        taken: list[np.ndarray] = []
        for j in range(3):
            pos = _free_spot(rng, base, taken, 1.2)
            taken.append(pos)
            agents.append(Stander(j, sample_body(rng), pos, float(rng.uniform(0, 2 * np.pi)),
                                  str(rng.choice(["standing", "standing", "carrying"]))))
        for scene in (base, PeopleTrack(agents).scene_at(base, 0.0)):
            frame = rig.render(scene, rng)
            got = label_candidates(frame, cfg, mixed_share=None)  # the paper's rule: anything else is NotHuman
            images.extend(got.images)
            labels.extend(got.labels)
            stats["human"] += 2 * got.stats["human"]
            stats["not_human"] += 2 * got.stats["not_human"]
    return images, labels, stats


def adapt(det: VoxelCnnDetector, n_layouts: int, seed: int, epochs: int, real_fraction: float = 0.1
          ) -> tuple[VoxelCnnDetector, dict]:
    """Fine-tune the shipped classifier on simulated-lab candidates plus as many real images (replay)."""
    t0 = time.perf_counter()
    sim_imgs, sim_y, stats = lab_training_images(n_layouts, seed)
    folder = data_path("voxel", "dybedal")
    names, labels = list_names(folder)
    pick = split_indices(labels, [real_fraction, 1 - real_fraction], seed)[0]  # 0.1: 1,152 real images
    real = read_labelled_images(folder, [names[i] for i in pick])
    clf = VoxelImageClassifier.load(DEFAULT_MODEL)
    clf.warm_start = True
    clf.train = dataclasses.replace(clf.train_, epochs=epochs, learning_rate=0.005, seed=seed, threads=1)
    clf.fit(list(real.images) + sim_imgs, np.r_[real.labels, np.asarray(sim_y, dtype=np.int64)])
    stats |= {"real_images": len(real), "epochs": epochs, "seconds": time.perf_counter() - t0}
    return VoxelCnnDetector.from_classifier(clf, det.config), stats


def run(out: Path, quick: bool, seed: int, model: Path | None) -> dict:
    rng = np.random.default_rng(seed)
    base = make_scene("laboratory_empty", rng, size=(8.0, 8.0))
    poses = ceiling_poses(base)
    rig = DepthSensorRig(poses, KINECT_V2)
    det = VoxelCnnDetector.load(model) if model else VoxelCnnDetector.default()
    det.config = detector_config(base)
    t0 = time.perf_counter()
    acc = accuracy_study(det, base, rig, 1 if quick else 20, rng)
    seq_state = rng.bit_generator.state  # the adapted detector sees exactly the same sequence
    seq = sequence_study(det, base, rig, 2 if quick else 80, 0.5, rng)
    adapted, adapt_stats = adapt(det, 1 if quick else 12, seed + 1000, 1 if quick else 3, 0.02 if quick else 0.1)
    rng.bit_generator.state = seq_state
    seq_adapted = sequence_study(adapted, base, rig, 2 if quick else 80, 0.5, rng)
    seq_adapted["adaptation"] = adapt_stats
    # Beyond the paper: the static background (one frame of the empty lab) removed before clustering.
    bg_det = VoxelCnnDetector.from_classifier(det.classifier_, det.config)
    empty = rig.render(base, np.random.default_rng(seed + 7))
    bg_det.fit_background([(empty.points, empty.poses)])
    rng.bit_generator.state = seq_state
    seq_background = sequence_study(bg_det, base, rig, 2 if quick else 80, 0.5, rng)
    results = {"lsn_version": __version__, "seed": seed, "quick": quick, "accuracy": acc, "sequence": seq,
               "sequence_lab_adapted": seq_adapted, "sequence_background_removed": seq_background,
               "paper": {"mean_abs_error": 0.037, "height": "1.76 +- 0.06 m for 1.75 m", "recall": 0.769,
                         "precision": 0.999, "f1": 0.87},
               "seconds": time.perf_counter() - t0}
    config = {"detector": to_dict(det.config), "sensors": [p.tolist() for p in poses], "camera": "KINECT_V2",
              "scene": {"kind": "laboratory_empty", "size": [8.0, 8.0], "objects": len(base.objects)},
              "match_radius_m": MATCH_RADIUS, "model": str(model) if model else "lsn/models/voxel_default"}
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    (out / "config.json").write_text(json.dumps(config, indent=1) + "\n", encoding="utf-8")
    return results


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent.parent / "results" / "voxel_sim")
    ap.add_argument("--quick", action="store_true", help="1 accuracy frame and 2 sequence frames")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--model", type=Path, default=None, help="model path (default: the shipped one)")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s: %(message)s")
    r = run(args.out, args.quick, args.seed, args.model)
    a, s = r["accuracy"], r["sequence"]["counts"]
    print(f"accuracy: {a['detected']}/{a['people']} standing people detected, mean |dx|,|dy| "
          f"{a['mean_abs_error_xy_axes']}, height error {a['height_error_mean']} +- {a['height_error_std']}")
    print(f"sequence: recall {s['recall']:.3f} precision {s['precision']:.3f} f1 {s['f1']:.3f}; "
          f"failures {r['sequence']['failures']}; false positives {r['sequence']['false_positives_by_object_class']}")
    s2 = r["sequence_lab_adapted"]
    print(f"lab-adapted: recall {s2['counts']['recall']:.3f} precision {s2['counts']['precision']:.3f} "
          f"f1 {s2['counts']['f1']:.3f}; failures {s2['failures']}; false positives {s2['false_positives_by_object_class']}")
    s3 = r["sequence_background_removed"]
    print(f"background removed: recall {s3['counts']['recall']:.3f} precision {s3['counts']['precision']:.3f} "
          f"f1 {s3['counts']['f1']:.3f}; failures {s3['failures']}; false positives {s3['false_positives_by_object_class']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
