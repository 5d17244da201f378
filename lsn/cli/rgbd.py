"""``lsn detect rgbd``, ``lsn train rgbd`` and ``lsn bench rgbd``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from lsn.cli import Command, non_negative_int, positive_int
from lsn.config import load_toml, pipeline_names, pipeline_path
from lsn.errors import DataFileError, InputError, NoFloorError

if TYPE_CHECKING:
    import numpy as np

    from lsn.rgbd.config import SurfaceNormalConfig
    from lsn.rgbd.detector import SurfaceNormalDetector


def read_cloud_file(path: Path) -> np.ndarray:
    """An organised (h, w, 3) or (n, 3) float64 cloud from a .pcd / .ply / .npz file."""
    from lsn.io.cloud import read_cloud

    return read_cloud(path, organized=True).points


_MAX_POSE_BYTES = 1 << 16  # a 4x4 pose takes 128 bytes as .npy, a few hundred as text


def _read_pose(path: Path) -> np.ndarray:
    import numpy as np  # lazy: keeps lsn --help fast

    from lsn.limits import parse_json, read_text

    if path.is_file() and path.stat().st_size > _MAX_POSE_BYTES:
        raise DataFileError(f"{path}: {path.stat().st_size:,} bytes; a 4x4 pose file is at most {_MAX_POSE_BYTES:,}")
    try:
        if path.suffix == ".npy":
            if not path.is_file():
                raise DataFileError(f"{path}: no such pose file")
            pose = np.load(path, allow_pickle=False)
        elif path.suffix == ".json":
            pose = parse_json(read_text(path, what="pose file", max_bytes=_MAX_POSE_BYTES), path, what="pose")
            pose = np.asarray(pose, dtype=np.float64)
        else:
            pose = np.loadtxt(read_text(path, what="pose file", max_bytes=_MAX_POSE_BYTES).splitlines(), dtype=np.float64)
    except (OSError, ValueError, TypeError, EOFError) as exc:
        if isinstance(exc, DataFileError):
            raise
        raise DataFileError(f"{path}: cannot read a 4x4 pose ({exc})") from exc
    if pose.dtype.kind not in "iuf":
        raise DataFileError(f"{path}: a pose must hold 16 numbers, got dtype {pose.dtype}")
    pose = np.asarray(pose, dtype=np.float64)
    if pose.size != 16:
        raise DataFileError(f"{path}: a pose needs 16 numbers (4x4 sensor-to-floor), got {pose.size}")
    return pose.reshape(4, 4)


def _floor_plane(text: str) -> list[float]:
    try:
        vals = [float(v) for v in text.split(",")]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"--floor-plane wants A,B,C,D numbers, got {text!r}") from exc
    if len(vals) != 4:
        raise argparse.ArgumentTypeError(f"--floor-plane wants 4 numbers A,B,C,D, got {len(vals)}")
    return vals


def _pose_arguments(p: argparse.ArgumentParser, floor_help: str = "find the floor in the cloud (the default)",
                    floor_choices: tuple[str, ...] = ("auto",)) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--floor", choices=floor_choices, default=None, help=floor_help)
    g.add_argument("--floor-plane", type=_floor_plane, default=None, metavar="A,B,C,D",
                   help="floor plane a x + b y + c z + d = 0 in the sensor frame (either sign)")
    g.add_argument("--pose", type=Path, default=None, metavar="FILE",
                   help="4x4 sensor-to-floor transform (text, .npy or .json)")
    _pipeline_argument(p)
    p.add_argument("--model", type=Path, default=None, metavar="FILE", help="model file (default: the shipped one)")


def _pipeline_argument(p: argparse.ArgumentParser, help: str = "pipeline preset") -> None:
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help=f"{help}: a name in pipelines/ ({', '.join(pipeline_names('rgbd_'))}) or a .toml file")


def _config(args: argparse.Namespace) -> SurfaceNormalConfig | None:
    from lsn.rgbd.config import SurfaceNormalConfig  # lazy: keeps lsn --help fast

    return load_toml(SurfaceNormalConfig, pipeline_path(args.pipeline, prefix="rgbd_")) if args.pipeline else None


def _pose_kwargs(args: argparse.Namespace) -> dict:
    if args.pose is not None:
        return {"pose": _read_pose(args.pose)}
    if args.floor_plane is not None:
        return {"floor_plane": args.floor_plane}
    return {"auto_floor": True}


def _detector(args: argparse.Namespace) -> SurfaceNormalDetector:
    from lsn.rgbd.detector import SurfaceNormalDetector  # lazy: keeps lsn --help fast

    config = _config(args)
    if args.model is not None:
        return SurfaceNormalDetector.load(args.model, config, pipeline=args.pipeline)
    return SurfaceNormalDetector.default(config, pipeline=args.pipeline)


# ---------------------------------------------------------------- detect
_CLOUD_SUFFIXES = (".pcd", ".ply", ".npz")


def _detect_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", type=Path, metavar="FILE|DIR|BAG",
                   help="point cloud (.pcd, .ply, .npz) in the sensor frame, metres; or the frames of one camera in "
                   "order: a folder of PCD/PLY clouds (name order) or a bag with PointCloud2 (ROS 1 .bag, ROS 2 "
                   "folder, .db3, .mcap, .zip)")
    _pose_arguments(p, floor_help="find the floor in the cloud (the default); over a sequence it is fitted on the first "
                    "frame, checked on each later one and fitted again only when it no longer fits (a frame without a "
                    "floor keeps the last good one)")
    p.add_argument("--topic", default=None, help="a bag's PointCloud2 topic (default: its only one)")
    p.add_argument("--keep-static", action="store_true",
                   help="over a sequence, also report people standing on what never moved (by default a fixed camera's "
                   "static background, lsn.background, drops them after 10 frames unless they score >= 0.97)")
    p.add_argument("--no-lookahead", action="store_true",
                   help="over a sequence, judge each frame by the frames before it only (as a live camera's are); by "
                   "default the static background first sees the recording's first 10 frames, so that a monitor is no "
                   "person in those frames either")
    p.add_argument("--json", action="store_true",
                   help="print one JSON frame, one line per frame of a sequence (README: Output schema); a sequence's "
                   "lines add \"floor\": {\"status\", \"height\"} with the automatic floor (status fit, checked, refit or kept)")
    p.add_argument("--plot", type=Path, default=None, metavar="OUT.png", help="draw a top and a side view")
    p.add_argument("--overwrite", action="store_true", help="replace --plot if it exists")


_PLOT_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")


def _detect_run(args: argparse.Namespace) -> int:
    if args.plot is not None:
        from lsn.cli.output import check_file

        if args.plot.suffix.lower() not in _PLOT_SUFFIXES:
            raise InputError(f"--plot {args.plot}: writes {', '.join(_PLOT_SUFFIXES)} images")
        check_file(args.plot, overwrite=args.overwrite, option="--plot")
    det = _detector(args)
    if _is_sequence(args.file):
        if args.plot is not None:
            raise InputError("--plot draws one cloud; give a .pcd/.ply/.npz file, not a folder or bag")
        return _detect_sequence(args, det)
    cloud = read_cloud_file(args.file)
    people = det.detect(cloud, return_clusters=args.plot is not None, **_pose_kwargs(args))
    if args.json:
        from lsn.io.detections import frame_json

        print(json.dumps(frame_json(args.file.name, None, [p.to_json() for p in people])))
    else:
        print(f"{args.file}: {len(people)} people")
        for k, p in enumerate(people):
            x, y, z = p.position
            print(f"  {k}: position ({x:.2f}, {y:.2f}, {z:.2f}) m, height {p.height:.2f} m, "
                  f"score {p.score:.2f}, {p.n_clusters} clusters")
    if args.plot is not None:
        from lsn.rgbd.display import DetectionDisplay

        DetectionDisplay.from_detector(det, cloud, people).save(args.plot)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0



def _is_sequence(path: Path) -> bool:
    """A folder of clouds or a bag (anything but a single cloud file)."""
    return path.is_dir() or path.suffix.lower() not in _CLOUD_SUFFIXES


def _detect_sequence(args: argparse.Namespace, det: SurfaceNormalDetector) -> int:
    """People in each frame of a folder or bag, in order, with the floor tracked (:class:`lsn.rgbd.floor.FloorTracker`)."""
    from lsn.background import StaticBackground
    from lsn.io.detections import frame_json
    from lsn.tracking.recording import iter_clouds  # lazy: keeps lsn --help fast

    kwargs = _pose_kwargs(args)
    tracker = det.floor_tracker() if kwargs.pop("auto_floor", False) else None
    background = None if args.keep_static else StaticBackground()
    if background is not None and not args.no_lookahead:
        det.prime_background(background, (c for _, _, c in iter_clouds(args.file, args.topic)),
                             auto_floor=tracker is not None, **kwargs)
    folder = args.file.is_dir() and not (args.file / "metadata.yaml").is_file()
    n = 0
    for stamp, name, cloud in iter_clouds(args.file, args.topic):
        try:
            people = det.detect(cloud, floor_tracker=tracker, background=background, **kwargs)
        except NoFloorError as exc:
            if tracker is None or "plane_" in vars(tracker):
                raise
            print(f"{name}: skipped, no floor found yet ({exc})", file=sys.stderr)  # the frame, not the sequence
            continue
        n += 1
        floor = {"status": tracker.status_, "height": round(float(tracker.plane_[3]), 4)} if tracker else None
        if args.json:
            extras = {"floor": floor} if floor else {}
            print(json.dumps(frame_json(name, None if folder else stamp, [p.to_json() for p in people], **extras)), flush=True)
            continue
        where = name if folder else f"{name} {stamp:.3f} s"
        said = f" (floor {floor['status']}, {floor['height']:.2f} m below)" if floor else ""
        print(f"{where}: {len(people)} people{said}", flush=True)
        for k, p in enumerate(people):
            x, y, z = p.position
            print(f"  {k}: position ({x:.2f}, {y:.2f}, {z:.2f}) m, height {p.height:.2f} m, "
                  f"score {p.score:.2f}, {p.n_clusters} clusters")
    if tracker is not None and "plane_" not in vars(tracker):
        raise InputError(f"{args.file}: no floor found in any frame; give --floor-plane or --pose")
    if tracker is not None and not args.json:
        print(f"{n} frames; floor fitted {tracker.n_fits_} times, kept the last good one in {tracker.n_kept_}")
    if background is not None and not args.json and "n_frames_" in vars(background):
        print(f"static background: dropped {background.n_suppressed_} detections on what never moved "
              f"(restarted {background.n_resets_} times)")
    return 0

# ---------------------------------------------------------------- train
def _train_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=None, help="model file to write (default: the shipped lsn/models/rgbd_default.npz)")
    _pipeline_argument(p, "pipeline preset to train for")
    p.add_argument("--training", type=Path, default=None, metavar="TOML", help="TrainingConfig settings (frames, poses, ...)")
    p.add_argument("--seed", type=non_negative_int, default=None, help="seed of the simulated training set (default 0)")
    p.add_argument("--negative-frames", type=non_negative_int, default=None, help="people-free frames of the own furnished rooms (default 240)")
    p.add_argument("--positive-frames", type=non_negative_int, default=None, help="people-only frames (default 400)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--overwrite", action="store_true", help="replace --out if it exists")
    p.add_argument("--json", action="store_true", help="print the sample counts as JSON")


def _train_run(args: argparse.Namespace) -> int:
    import dataclasses

    import numpy as np  # lazy: keeps lsn --help fast

    from lsn.cli.output import check_file
    from lsn.rgbd.config import SurfaceNormalConfig
    from lsn.rgbd.detector import DEFAULT_MODEL, SurfaceNormalDetector
    from lsn.studies.rgbd_training import TrainingConfig, training_set

    args.out = args.out or DEFAULT_MODEL
    check_file(args.out, overwrite=args.overwrite)
    config = _config(args) or SurfaceNormalConfig()
    tcfg = load_toml(TrainingConfig, args.training) if args.training is not None else TrainingConfig()
    over = {"seed": args.seed, "n_negative_frames": args.negative_frames, "n_positive_frames": args.positive_frames}
    tcfg = dataclasses.replace(tcfg, **{k: v for k, v in over.items() if v is not None})
    det = SurfaceNormalDetector(config)
    x, y, counts = training_set(det, tcfg, progress=not args.no_progress)
    if len(np.unique(y)) < 2:
        raise InputError(f"training set has only one class ({counts}); use more frames")
    det.fit_features(x, y)
    det.training_ = {**counts, "seed": tcfg.seed, "training_config": dataclasses.asdict(tcfg)}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    det.save(args.out)
    summary = {"model": str(args.out), "bytes": args.out.stat().st_size, **counts}
    print(json.dumps(summary) if args.json else "\n".join(f"{k}: {v}" for k, v in summary.items()))
    return 0


# ---------------------------------------------------------------- bench
def _bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("file", type=Path, nargs="?", default=None, metavar="FILE",
                   help="cloud to time (default: a fixed simulated 640x480 office frame with three people)")
    _pose_arguments(p, floor_choices=("auto", "every", "once", "known"),
                    floor_help="auto: the frames of a static camera, as `lsn detect rgbd DIR_OR_BAG` takes them (the "
                    "default): the floor fitted on the first frame, then checked on each; every: fitted in every frame "
                    "(`lsn detect rgbd FILE`, one cloud); once: found once before timing and kept (as `lsn track rgbd`); "
                    "known: the simulated frame's camera pose")
    p.add_argument("--people", type=positive_int, default=None, metavar="N",
                   help="paste N simulated people into FILE, a real people-free cloud (a z-buffer composite at its own "
                   "camera pose; --floor known: that pose)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the --people composite")
    p.add_argument("--repeat", type=positive_int, default=30, help="timed runs (median reported)")
    p.add_argument("--warmup", type=non_negative_int, default=3, help="untimed runs first")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _floor_mode(args: argparse.Namespace) -> str:
    """How the bench gets the sensor pose, in words (the floor line of its output)."""
    if args.floor == "known":
        return "given: the simulator's camera pose" if args.people is None else "given: the composite's camera pose"
    if args.floor == "once":
        return "estimated once before timing, then kept (as `lsn track rgbd`)"
    if args.floor == "every":
        return "every: estimated in every frame (as `lsn detect rgbd FILE` on one cloud)"
    if args.pose is not None:
        return f"given: pose {args.pose}"
    if args.floor_plane is not None:
        return f"given: plane {','.join(f'{v:g}' for v in args.floor_plane)}"
    return "auto: fitted on the first frame, then checked on each (as `lsn detect rgbd DIR_OR_BAG` on a static camera)"


def _bench_run(args: argparse.Namespace) -> int:
    from lsn.cli.bench_rgbd import bench, composite_frame, simulated_frame
    from lsn.rgbd.detector import STAGES  # lazy: keeps lsn --help fast

    det = _detector(args)
    if args.people is not None:
        if args.file is None:
            raise InputError("--people pastes people into a real people-free cloud: give its FILE")
        frame, desc = composite_frame(args.file, args.people, args.seed)
        cloud = frame.points
        kwargs = {"pose": frame.pose} if args.floor == "known" else _pose_kwargs(args)
    elif args.file is not None:
        if args.floor == "known":
            raise InputError("--floor known is the simulated frame's pose; for a FILE give --pose or --floor-plane")
        cloud, desc = read_cloud_file(args.file), str(args.file)
        kwargs = _pose_kwargs(args)
    else:
        frame, desc = simulated_frame()
        cloud = frame.points
        kwargs = {"pose": frame.pose} if args.floor == "known" else _pose_kwargs(args)
    if args.floor == "once":
        kwargs = {"pose": det.resolve_pose(cloud, auto_floor=True)}
    elif kwargs.get("auto_floor") and args.floor != "every":
        kwargs = {"floor_tracker": det.floor_tracker()}  # one tracker over the repeated frames
    res = bench(det, cloud, repeat=args.repeat, warmup=args.warmup, **kwargs)
    res["frame"] = desc
    res["pose_from"] = next(iter(kwargs))
    if "floor_tracker" in kwargs:
        res["floor_fits"] = kwargs["floor_tracker"].n_fits_
    res["floor"] = _floor_mode(args)
    res["threads"] = det.config.input.threads
    res["pipeline"] = args.pipeline or "the model's own config (as `lsn detect rgbd`)"
    if args.json:
        print(json.dumps(res))
    else:
        print(f"{desc}: {res['median_ms']:.1f} ms median ({res['fps']:.1f} frames/s, min {res['min_ms']:.1f} ms, "
              f"CPU {res['cpu_ms']:.1f} ms), "
              f"{res['n_people']} people, peak traced {res['peak_traced_mib']:.0f} MiB, max RSS {res['max_rss_mib']:.0f} MiB")
        print(f"  floor: {res['floor']}; threads: {res['threads']} (InputConfig.threads); pipeline: {res['pipeline']}")
        print(f"  {'stage':<9} {'wall ms':>8} {'CPU ms':>8}")
        for s in STAGES:
            print(f"  {s:<9} {res['stages_ms'][s]:8.2f} {res['stages_cpu_ms'][s]:8.2f}")
    return 0


# ---------------------------------------------------------------- eval
def _eval_arguments(p: argparse.ArgumentParser) -> None:
    _pipeline_argument(p)
    p.add_argument("--model", type=Path, default=None, metavar="FILE", help="model file (default: the shipped one)")
    p.add_argument("--category", choices=("standing", "sitting", "occluded", "all", "none"), default="all",
                   help="held-out category (none: only --side-by-side, --groups, --placements)")
    p.add_argument("--frames", type=positive_int, default=40, help="held-out frames per category")
    p.add_argument("--side-by-side", type=non_negative_int, default=0, metavar="N",
                   help="also measure the merge rate of the paper's and the chain assembly on N pairs 0.4-0.6 m apart")
    p.add_argument("--groups", type=non_negative_int, default=0, metavar="N",
                   help="also N frames each of touching pairs (0.35-0.6 m apart), groups of 5, groups of 3-6 and rows of 3-6 "
                   "shoulder to shoulder facing the camera (seeds --seed + 3000 ..)")
    p.add_argument("--placements", type=non_negative_int, default=0, metavar="N",
                   help="also N frames each of offices and labs with desks, monitors and PC towers seen by a robot, "
                   "tripod and elevated camera (Kinect v1 or Xtion; seeds --seed + 4000 ..): F1 per placement")
    p.add_argument("--sequences", type=non_negative_int, default=0, metavar="N",
                   help="also N fixed-camera sequences (elevated camera, a lab or office with desks, monitors, towers and "
                   "4 coat stands, plants, pillars or towers on cabinets, 3 people walking in; seeds --seed + 6000 ..): "
                   "F1 frame by frame and with the static background model (lsn.background)")
    p.add_argument("--sequence-frames", type=positive_int, default=40, metavar="N", help="frames per sequence (0.5 s apart)")
    p.add_argument("--sequence-camera", type=_camera_triple, default=None, metavar="H,PITCH,ROLL",
                   help="fix the sequences' camera: height (m), pitch down and roll (deg); default: drawn (elevated placement)")
    p.add_argument("--seed", type=non_negative_int, default=1000, help="seed of the held-out frames")
    p.add_argument("--sensor", choices=("kinect_v1", "xtion", "kinect_v2", "kinect_v1_qvga"), default="kinect_v1",
                   help="the depth camera that renders the held-out frames of --category (kinect_v2: a time-of-flight "
                   "camera the model never saw; kinect_v1_qvga: the Kinect v1 at 320x240)")
    p.add_argument("--floor", choices=("known", "auto"), default="known",
                   help="known: the detector gets the simulator's camera pose (the default); auto: it finds the floor in "
                   "each cloud, and over a sequence with one floor tracker, as `lsn detect rgbd` does by default "
                   "(frames whose floor is not found give nobody: floor_failures; floor_wrong counts those given a "
                   "floor more than 0.1 m or 5 deg off)")
    p.add_argument("--backgrounds", default=None, metavar="SCENES",
                   help="instead: composite frames, simulated people in real people-free clouds; comma-separated "
                   "scenes of the data folder's rgbd/pcl (office, desk) or cloud files, each scored on its own "
                   "(seeds: --seed + 2000)")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _camera_triple(text: str) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in text.split(","))
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"wants H,PITCH,ROLL numbers, got {text!r}") from exc
    if len(vals) != 3 or not (0.2 <= vals[0] <= 5.0 and 0.0 <= vals[1] <= 80.0 and abs(vals[2]) <= 45.0):
        raise argparse.ArgumentTypeError(f"wants height 0.2-5 m, pitch 0-80 deg, roll -45..45 deg, got {text!r}")
    return vals  # type: ignore[return-value]


def _eval_composite(args: argparse.Namespace, det: SurfaceNormalDetector, cats: tuple[str, ...]) -> int:
    from lsn.studies.rgbd_composite import evaluate_composite, load_backgrounds

    scenes = {name: load_backgrounds([name]) for name in args.backgrounds.split(",") if name}
    res = evaluate_composite(det, scenes, args.frames, seed=args.seed + 2000, categories=cats, floor=args.floor)
    if args.json:
        print(json.dumps(res))
        return 0
    for cat in cats:
        for name, r in res[cat].items():
            print(f"{cat:<9} {name:<7} detection rate {100 * r['detection_rate']:5.1f} % ({r['detected']}/{r['people']}), "
                  f"{r['fp_per_frame']:.2f} false positives per frame ({r['frames']} frames)")
    e = res["empty"]
    print(f"empty backgrounds: {e['false_positives']} false positives in {e['frames']} clouds")
    return 0


def _eval_run(args: argparse.Namespace) -> int:
    from lsn.studies import rgbd_evaluation as ev
    from lsn.studies.rgbd_evaluation import CATEGORIES, evaluate, held_out_frames, merge_rates, side_by_side_frames

    det = _detector(args)
    cats = CATEGORIES if args.category == "all" else () if args.category == "none" else (args.category,)
    if args.backgrounds:
        return _eval_composite(args, det, cats)
    res: dict = {}
    for k, cat in enumerate(cats):
        frames = list(held_out_frames(cat, args.frames, seed=args.seed + 100 * k, camera=ev.EVAL_SENSORS[args.sensor]))
        res[cat] = evaluate(det, frames, floor=args.floor)
    if args.side_by_side:
        res["side_by_side"] = merge_rates(det, list(side_by_side_frames(args.side_by_side, seed=args.seed + 7)))
    if args.groups:
        for k, (name, kwargs) in enumerate(ev.GROUP_SETS):
            frames = list(ev.group_frames(args.groups, seed=args.seed + 3000 + 10 * k, **kwargs))
            res[name] = ev.group_rates(det, frames, floor=args.floor)
    if args.placements:
        for k, name in enumerate(ev.PLACEMENTS):
            frames = list(ev.placement_frames(name, args.placements, seed=args.seed + 4000 + 10 * k))
            res[f"placement_{name}"] = ev.f1_rates(evaluate(det, frames, floor=args.floor))
    if args.sequences:
        from lsn.background import StaticBackground

        parts = [ev.sequence_rates(det, ev.fixed_camera_sequence(args.sequence_frames, seed=args.seed + 6000 + k,
                                                                 camera=args.sequence_camera, n_torso_clutter=4),
                                   StaticBackground(), floor=args.floor)
                 for k in range(args.sequences)]
        res["sequences"] = {key: ev.f1_rates(ev.sum_rates([p[key] for p in parts])) for key in parts[0]}
    if args.json:
        print(json.dumps(res))
    else:
        for cat in cats:
            r = res[cat]
            print(f"{cat:<9} detection rate {100 * r['detection_rate']:5.1f} % ({r['detected']}/{r['people']}), "
                  f"{r['fp_per_frame']:.2f} false positives per frame ({r['frames']} frames)")
        for name, _ in ev.GROUP_SETS:
            if name in res:
                r = res[name]
                print(f"{name:<11} detection rate {100 * r['detection_rate']:5.1f} % ({r['detected']}/{r['people']}), "
                      f"all found in {100 * r['all_found_rate']:.0f} % of {r['frames']} frames, "
                      f"{r['fp_per_frame']:.2f} false positives per frame")
        for name in ev.PLACEMENTS:
            r = res.get(f"placement_{name}")
            if r:
                print(f"{name:<9} camera: F1 {r['f1']:.3f} (precision {r['precision']:.3f}, recall {r['recall']:.3f}), "
                      f"{r['fp_per_frame']:.2f} false positives per frame ({r['frames']} frames, {r['people']} people)")
        for key, r in res.get("sequences", {}).items():
            how = ("frame by frame" if key.startswith("single") else "static background") + (
                ", looking ahead" if "lookahead" in key else "") + (", from frame 10" if key.endswith("_settled") else "")
            print(f"sequences, {how:<47}: F1 {r['f1']:.3f} (precision {r['precision']:.3f}, recall {r['recall']:.3f}), "
                  f"{r['fp_per_frame']:.2f} false positives per frame ({r['frames']} frames, {r['people']} people)")
        for rule, r in res.get("side_by_side", {}).items():
            print(f"side by side, {rule} assembly: merged {100 * r['merged_rate']:.0f} %, "
                  f"both found {100 * r['both_found_rate']:.0f} % of {r['frames']} pairs")
    return 0


def _bench_floor_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", type=Path, nargs="+", metavar="FILE", help="clouds (.pcd, .ply, .npz) in the camera's frame")
    p.add_argument("--seeds", type=positive_int, default=20, help="RANSAC seeds to fit each cloud with")
    p.add_argument("--people", type=positive_int, default=None, metavar="N",
                   help="also fit composites: N simulated people pasted into each FILE, a real people-free cloud")
    p.add_argument("--composites", type=positive_int, default=4, metavar="K",
                   help="with --people: composites of seeds 0 .. K-1 per FILE")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _bench_floor_run(args: argparse.Namespace) -> int:
    from lsn.cli.bench_floor import floor_stability  # lazy: keeps lsn --help fast
    from lsn.cli.bench_rgbd import composite_frame

    rows = []
    for path in args.files:
        clouds = [(str(path), read_cloud_file(path))]
        if args.people is not None:
            clouds += [(f"{path} + {args.people} people (seed {s})", composite_frame(path, args.people, s)[0].points)
                       for s in range(args.composites)]
        for name, cloud in clouds:
            rows.append({"cloud": name, **floor_stability(cloud, args.seeds)})
    if args.json:
        print(json.dumps({"seeds": args.seeds, "clouds": rows}))
        return 0
    for r in rows:
        if "height_median" not in r:
            print(f"{r['cloud']}: no floor in any of {r['fits']} fits ({r['first_failure']})")
            continue
        print(f"{r['cloud']}: sensor {r['height_median']:.3f} m above the floor (range {r['height_min']:.3f}-"
              f"{r['height_max']:.3f}, sd {100 * r['height_sd']:.1f} cm), normals within {r['angle_max_deg']:.2f} deg "
              f"({r['off_1deg']} of {r['fits'] - r['failed']} fits > 1 deg off), {r['failed']} of {r['fits']} found no "
              f"floor, {r['median_ms']:.1f} ms a fit")
    return 0


COMMANDS = [
    Command("detect", "rgbd", "find people in an RGB-D point cloud (local surface normals)", _detect_arguments, _detect_run),
    Command("train", "rgbd", "train the RGB-D detector on simulated frames and save the model", _train_arguments, _train_run),
    Command("eval", "rgbd", "evaluate the RGB-D detector on held-out simulated rooms or composite real-background frames", _eval_arguments, _eval_run),
    Command("bench", "rgbd", "time the RGB-D detector (ms per stage, frames/s, peak memory)", _bench_arguments, _bench_run),
    Command("bench", "floor", "how far the RGB-D floor fit wanders with its RANSAC seed, and its ms a fit",
            _bench_floor_arguments, _bench_floor_run),
]
