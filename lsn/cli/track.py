"""The tracking commands: ``lsn track laser | rgbd | voxel`` and ``lsn bench track``.

``lsn track laser BAG --topic /scan [--fixed-frame odom] [--json] [--out-bag OUT.bag] [--plot OUT.gif]
[--rerun OUT.rrd]``
prints one line (or JSON object) per scan:
``{"stamp", "frame_id", "tracks": [{"id", "position", "fixed_position", "velocity", "score", "age"}]}`` (and
``"height"`` where the tracker estimates one: the voxel rig).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterator
from pathlib import Path

from lsn.cli import Command, check_score, positive_float, positive_int
from lsn.errors import InputError

# ------------------------------------------------------------------------------------ shared


def _common_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="one JSON object per frame: stamp, frame_id, tracks")
    p.add_argument("--tracking", type=Path, default=None, metavar="TOML",
                   help="tracking settings ([tracker], [static_map], ... of lsn.tracking.people.PeopleTrackingConfig); "
                        "what the file leaves out keeps the sensor's default (PeopleTrackingConfig.for_sensor, "
                        "listed in results/tracking/config.json)")
    p.add_argument("--no-static-map", action="store_true", help="no map of static clutter (the travel rule stays)")
    p.add_argument("--plot", type=Path, default=None, metavar="OUT.gif|OUT.mp4",
                   help="draw the frames, detections and tracks as an animation (mp4 needs ffmpeg)")
    p.add_argument("--rerun", type=Path, default=None, metavar="OUT.rrd",
                   help="log the frames, detections and tracks to a Rerun recording as they are tracked (view it with "
                        "`rerun OUT.rrd`; needs the viz extra: pip install 'lsn[viz]')")
    p.add_argument("--overwrite", action="store_true", help="replace --plot, --rerun (and --out-bag) if they exist")
    p.add_argument("--plot-frames", type=positive_int, default=300, help="frames drawn by --plot, from the start (default 300)")


def _tracking_config(args: argparse.Namespace, sensor: str):  # noqa: ANN202 - a PeopleTrackingConfig
    """The sensor's default (PeopleTrackingConfig.for_sensor) with --tracking TOML's keys over it; --no-static-map
    applied."""
    import dataclasses

    from lsn.config import load_toml
    from lsn.tracking.people import PeopleTrackingConfig

    cfg = PeopleTrackingConfig.for_sensor(sensor)
    if args.tracking is not None:
        cfg = load_toml(PeopleTrackingConfig, args.tracking, base=cfg)
    if args.no_static_map:
        cfg = dataclasses.replace(cfg, use_static_map=False)
    return cfg


def _check_outputs(args: argparse.Namespace) -> None:
    """--plot and --out-bag can be written (and do not replace a file without --overwrite), before any tracking."""
    from lsn.cli.output import check_file

    if args.plot is not None:
        if args.plot.suffix.lower() not in (".gif", ".mp4"):
            raise InputError(f"--plot {args.plot}: writes .gif or .mp4")
        check_file(args.plot, overwrite=args.overwrite, option="--plot")
    if getattr(args, "out_bag", None) is not None:
        check_file(args.out_bag, overwrite=args.overwrite, option="--out-bag")
    if args.rerun is not None:
        from lsn.cli.track_rerun import check_available

        if args.rerun.suffix.lower() != ".rrd":
            raise InputError(f"--rerun {args.rerun}: writes a .rrd file")
        check_available()
        check_file(args.rerun, overwrite=args.overwrite, option="--rerun")


def _logged(frames: Iterator, args: argparse.Namespace, sensor: str, fixed: bool = False) -> Iterator:
    """``frames``, logged to --rerun as they pass when it is given."""
    if args.rerun is None:
        return frames
    from lsn.cli.track_rerun import RerunLog, logged

    return logged(frames, RerunLog(args.rerun, sensor, fixed=fixed))


def _emit(frames: Iterator, args: argparse.Namespace) -> list:
    """Print every frame; keep what --plot and --out-bag need."""
    out = sys.stdout
    kept = []
    keep_frames = args.plot is not None or getattr(args, "out_bag", None) is not None
    n = 0
    try:
        for f in frames:
            if args.json:
                out.write(json.dumps(f.to_json()) + "\n")
            else:
                tracks = " ".join(f"{t.id}:({t.position[0]:.2f},{t.position[1]:.2f})" for t in f.tracks)
                out.write(f"{f.stamp:.3f}  tracks {len(f.tracks)}  {tracks}\n")
            if keep_frames:
                keep = args.plot is not None and n < args.plot_frames
                kept.append(f if keep else f.__class__(f.stamp, f.frame_id, None, f.tracks, f.sensor_pose, None))
            n += 1
        out.flush()
    except BrokenPipeError:  # the reader (e.g. `head`) stopped listening
        return kept
    return kept


def _plot(frames: list, args: argparse.Namespace, sensor: str) -> None:
    from lsn.cli.track_plot import animate  # lazy: keeps lsn --help fast

    path = animate(frames[: args.plot_frames], args.plot, sensor)
    print(f"wrote {path}", file=sys.stderr)


# ------------------------------------------------------------------------------------ laser


def _laser_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="a ROS bag (.bag, ROS 2 folder, or .bag.zip) holding sensor_msgs/LaserScan")
    p.add_argument("--topic", default="/scan", help="the LaserScan topic (default /scan)")
    p.add_argument("--fixed-frame", default=None, metavar="FRAME",
                   help="track in this frame of the bag's /tf (e.g. odom); positions are given in both frames")
    p.add_argument("--static-sensor", action="store_true",
                   help="the scanner stands still, so its own frame is fixed: keep the static map and the travel rule "
                        "there (by default they need --fixed-frame: in a moving frame nothing stands still)")
    p.add_argument("--model", default=None, help="a laser model file (default: the shipped one)")
    p.add_argument("--min-score", type=float, default=None, metavar="SCORE",
                   help="person score at which people reach the tracker (default 0.1): those below the tracker's "
                        "birth_score (0.5) only continue confirmed tracks -- a person seen by one leg goes on")
    p.add_argument("--leg-threshold", type=float, default=None,
                   help="leg score at which clusters are legs (default 0.2); it makes the people of a model that "
                        "pairs legs by rule, while a person model (the shipped one) takes its own candidate legs")
    p.add_argument("--out-bag", type=Path, default=None, metavar="OUT.bag",
                   help="write a copy of the bag with the tracks as visualization_msgs/MarkerArray on /people_tracks")
    p.add_argument("--batch", type=positive_int, default=256, help="scans detected at once (default 256)")
    _common_args(p)


def laser_detector(model: str | None, leg_threshold: float | None,  # noqa: ANN201 - a LaserLegDetector
                   min_score: float | None = None):
    """The laser detector for tracking (:func:`lsn.tracking.recording.laser_tracking_detector`): its person and leg
    thresholds lowered to ``min_score`` and ``leg_threshold`` (None: the tracking defaults)."""
    from lsn.laser.detector import DEFAULT_MODEL, LaserLegDetector
    from lsn.tracking.recording import LASER_LEG_THRESHOLD, LASER_PERSON_SCORE, laser_tracking_detector

    check_score("--min-score", min_score)
    check_score("--leg-threshold", leg_threshold)
    return laser_tracking_detector(LaserLegDetector.load(Path(model) if model else DEFAULT_MODEL),
                                   LASER_PERSON_SCORE if min_score is None else min_score,
                                   LASER_LEG_THRESHOLD if leg_threshold is None else leg_threshold)


def _laser(args: argparse.Namespace) -> int:
    from lsn.tracking.recording import laser_tracking_config, track_laser_bag  # lazy: keeps lsn --help fast

    _check_outputs(args)
    if args.static_sensor and args.fixed_frame:
        raise InputError("--static-sensor and --fixed-frame exclude each other: give the one that holds")
    det = laser_detector(args.model, args.leg_threshold, args.min_score)
    cfg = laser_tracking_config(not (args.static_sensor or args.fixed_frame), _tracking_config(args, "laser"))
    frames = track_laser_bag(args.bag, args.topic, det, fixed_frame=args.fixed_frame, config=cfg, batch=args.batch)
    kept = _emit(_logged(frames, args, "laser", fixed=args.fixed_frame is not None), args)
    if args.out_bag is not None:
        from lsn.io.markers import write_tracks_bag

        fixed = args.fixed_frame
        rows = [(f.stamp, fixed or f.frame_id, [(t.id, t.fixed_position if fixed else t.position) for t in f.tracks])
                for f in kept]
        write_tracks_bag(args.bag, args.out_bag, "/people_tracks", rows, overwrite=True)
        print(f"wrote {args.out_bag} (tracks on /people_tracks)", file=sys.stderr)
    if args.plot is not None:
        _plot(kept, args, "laser")
    return 0


# ------------------------------------------------------------------------------------ rgbd


def _rgbd_args(p: argparse.ArgumentParser) -> None:
    from lsn.cli.rgbd import _pose_arguments

    p.add_argument("source", type=Path, metavar="DIR_OR_BAG",
                   help="a folder of .pcd/.ply clouds (name order) or a bag with sensor_msgs/PointCloud2")
    p.add_argument("--topic", default=None, help="the PointCloud2 topic of a bag (default: its only one)")
    p.add_argument("--rate", type=positive_float, default=10.0, help="frames per second of a folder of clouds (default 10)")
    _pose_arguments(p)
    _common_args(p)


def _rgbd(args: argparse.Namespace) -> int:
    from lsn.cli.rgbd import _detector, _read_pose
    from lsn.tracking.recording import iter_clouds, track_rgbd_clouds  # lazy: keeps lsn --help fast

    _check_outputs(args)
    det = _detector(args)
    pose = _read_pose(args.pose) if args.pose is not None else None
    frames = track_rgbd_clouds(iter_clouds(args.source, args.topic, args.rate), det, pose=pose,
                               floor_plane=args.floor_plane, config=_tracking_config(args, "rgbd"))
    kept = _emit(_logged(frames, args, "rgbd"), args)
    if args.plot is not None:
        _plot(kept, args, "rgbd")
    return 0


# ------------------------------------------------------------------------------------ voxel


def _voxel_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("sequence", type=Path, help="a multi-sensor sequence .npz (lsn.io.sequence, e.g. lsn simulate)")
    p.add_argument("--model", type=Path, default=None, help="voxel model (default: the shipped one)")
    p.add_argument("--rate", type=positive_float, default=10.0, help="frames per second of the sequence (default 10)")
    _common_args(p)


def _voxel(args: argparse.Namespace) -> int:
    from lsn.io.sequence import load_sequence  # lazy: keeps lsn --help fast
    from lsn.tracking.recording import track_voxel_sequence
    from lsn.voxel.detector import VoxelCnnDetector

    _check_outputs(args)
    if not args.rate > 0:
        raise InputError(f"--rate must be > 0, got {args.rate}")
    det = VoxelCnnDetector.load(args.model) if args.model is not None else VoxelCnnDetector.default()
    seq = load_sequence(args.sequence)
    frames = ((k / args.rate, seq.frame(k), list(seq.poses)) for k in range(seq.n_frames))
    kept = _emit(_logged(track_voxel_sequence(frames, det, config=_tracking_config(args, "voxel")), args, "voxel"), args)
    if args.plot is not None:
        _plot(kept, args, "voxel")
    return 0


# ------------------------------------------------------------------------------------ bench


def _bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", nargs="?", default=None,
                   help="a laser bag for the end-to-end rate (default: the shared person-following benchmark bag)")
    p.add_argument("--topic", default="/scan_base2", help="its LaserScan topic (default /scan_base2)")
    p.add_argument("--people", type=positive_int, default=10, help="people in the tracker-only measurement (default 10)")
    p.add_argument("--frames", type=positive_int, default=2000, help="frames of the tracker-only measurement (default 2000)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")


def _bench(args: argparse.Namespace) -> int:
    from lsn.cli.bench_track import bench, describe  # lazy: keeps lsn --help fast

    result = bench(args.bag, args.topic, n_people=args.people, n_frames=args.frames)
    print(json.dumps(result) if args.json else describe(result))
    return 0


COMMANDS = [
    Command("track", "laser", "track people through the LaserScans of a bag (one line or JSON object per scan)",
            _laser_args, _laser),
    Command("track", "rgbd", "track people through RGB-D clouds (a folder of PCD/PLY files or a PointCloud2 bag)",
            _rgbd_args, _rgbd),
    Command("track", "voxel", "track people through a multi-sensor depth sequence (.npz)", _voxel_args, _voxel),
    Command("bench", "track", "speed of the tracker (ms a frame for 10 people) and of lsn track laser (scans/s)",
            _bench_args, _bench),
]
