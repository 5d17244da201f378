"""CLI commands of lsn.io: ``lsn info FILE`` (what a bag, cloud or image holds) and ``lsn bench io``."""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable
from pathlib import Path

from lsn.cli import Command, positive_int
from lsn.errors import DataFileError

_CLOUD_SUFFIXES = (".pcd", ".ply", ".npz")
_IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp", ".tif", ".tiff")


def _is_bag(path: Path) -> bool:
    name = path.name.lower()
    return path.is_dir() or name.endswith((".bag", ".db3", ".mcap", ".zip"))


def describe(path: Path) -> list[str]:
    """Lines describing a bag (topics, types, counts), a cloud, or an image."""
    import numpy as np  # lazy: keeps lsn --help fast

    from lsn.io import bag, cloud, images

    if path.suffix.lower() == ".npz" and _is_model_file(path):
        from lsn.model_file import describe_model

        return describe_model(path)
    if path.suffix.lower() in _CLOUD_SUFFIXES:
        c = cloud.read_cloud(path, organized=True)
        n_valid = int(c.valid().sum())
        lines = [
            f"{path}: point cloud, {c.width} x {c.height} ({'organized' if c.height > 1 else 'unorganized'}), "
            f"{c.n_points} points, {n_valid} finite, {c.n_points - n_valid} NaN/inf",
            f"  colours: {'yes' if c.colors is not None else 'no'}; labels: "
            + ("no" if c.labels is None else f"{sorted(set(np.unique(c.labels).tolist()))[:20]}"),
        ]
        if n_valid:
            pts = c.points[c.valid()]
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            lines.append(
                f"  extent: x {lo[0]:.3f}..{hi[0]:.3f}, y {lo[1]:.3f}..{hi[1]:.3f}, z {lo[2]:.3f}..{hi[2]:.3f} m"
            )
        if c.height > 1 and n_valid:
            lines.append(_camera_axes(c.points))
            lines.append(_pixel_step(c.points))
        if c.fields:
            lines.append(f"  other fields: {', '.join(sorted(c.fields))}")
        return lines
    if path.suffix.lower() in _IMAGE_SUFFIXES:
        img = images.read_gray_image(path)
        return [f"{path}: image {img.shape[1]} x {img.shape[0]} px, grey {img.min():.3f}..{img.max():.3f}"]
    if _is_bag(path):
        topics = bag.list_topics(path)
        lines = [f"{path}: ROS bag, {len(topics)} topics"]
        for topic, msgtype in topics.items():
            lines.append(f"  {topic}  {msgtype}  {bag.message_count(path, topic)} messages")
            if msgtype.replace("/msg/", "/") == "sensor_msgs/LaserScan":
                lines.append("    " + _scan_geometry_line(path, topic))
        return lines
    raise DataFileError(
        f"{path}: lsn reads bags (.bag, .db3, .mcap, .zip, ROS 2 folders), clouds (.pcd, .ply, .npz) and images"
    )


_AXES_NAMES = {((0.0, 1.0, 0.0), (0.0, 0.0, 1.0)): "the optical frame: x right, y down, z forward",
               ((0.0, 0.0, -1.0), (1.0, 0.0, 0.0)): "camera_link: x forward, y left, z up"}


def _camera_axes(points: object) -> str:
    """The line of ``lsn info`` that says which way an organised cloud's camera looks (``sensor_axes``)."""
    from lsn.rgbd.floor import FloorConfig, sensor_axes

    fc = sensor_axes(points, FloorConfig())  # type: ignore[arg-type]
    if fc.axes != "given":
        return "  camera axes: not read off the image (not one camera's rays); the floor fit takes the optical frame"
    name = _AXES_NAMES.get((fc.down, fc.forward), "neither the optical frame nor camera_link")
    fmt = ", ".join
    return (f"  camera axes from the image: down ({fmt(f'{v:g}' for v in fc.down)}), "
            f"forward ({fmt(f'{v:g}' for v in fc.forward)}): {name}")


def _pixel_step(points: object) -> str:
    """The line of ``lsn info`` with an organised cloud's angle between neighbouring pixels, beside the shipped RGB-D
    model's (it warns about clouds 1.5 times coarser)."""
    from lsn.rgbd.detector import TRAINED_PIXEL_DEG, is_coarse, pixel_step_deg

    step = pixel_step_deg(points)  # type: ignore[arg-type]
    if step is None:
        return "  pixel step: not measurable (too few neighbouring pixels with returns)"
    verdict = ("coarser than the shipped RGB-D model learnt from: expect more false people" if is_coarse(step)
               else "as the shipped RGB-D model learnt from")
    return (f"  pixel step: {step:.3f} deg ({step / TRAINED_PIXEL_DEG:.2f} x the {TRAINED_PIXEL_DEG:.3f} deg of the "
            f"640x480 training frames: {verdict})")


def _is_model_file(path: Path) -> bool:
    """Whether an ``.npz`` holds an lsn model's metadata member (by its name; nothing is unpacked)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            return any(n in ("meta_json.npy", "metadata.npy") for n in z.namelist()[:10_000])
    except (OSError, zipfile.BadZipFile):
        return False  # the cloud reader says what is wrong with it


GEOMETRY_SCANS = 100
"""Scans of a LaserScan topic that ``lsn info`` reads to describe the scanner."""


def _scan_geometry_line(path: Path, topic: str) -> str:
    """The scanner of a LaserScan topic (its first :data:`GEOMETRY_SCANS` scans) in one line."""
    from itertools import islice

    from lsn.io import bag
    from lsn.scan import scan_geometry

    scans = list(islice(bag.iter_scans(path, topic), GEOMETRY_SCANS))
    if not scans:
        return "scanner: no scan"
    g = scan_geometry(scans)
    beams = "/".join(str(b) for b in g["beams"])
    codes = ", ".join(f"{k.replace('_', ' ')} {100 * g[k]:.1f} %" for k in ("zero", "inf", "nan", "below_min", "above_max")
                      if g[k])
    return (f"scanner: {beams} beams, {g['fov_deg']:.1f} deg field of view ({g['angle_min_deg']:.1f}.."
            f"{g['angle_max_deg']:.1f}), step {g['step_deg']:.3f} deg, ranges {g['range_min']:g}..{g['range_max']:g} m, "
            f"no return {100 * g['no_return']:.1f} %" + (f" ({codes})" if codes else "")
            + f", returns {g['returns_min']:.2f}..{g['returns_max']:.2f} m (median {g['returns_median']:.2f}), "
            + ("stamps do not advance" if math.isnan(g["rate_hz"]) else f"{g['rate_hz']:.1f} scans/s")
            + f"; first {g['scans']} scans")


def _info_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", type=Path, help="bags, clouds, images or model files (.npz)")


def _info(args: argparse.Namespace) -> int:
    for f in args.files:
        print("\n".join(describe(f)))
    return 0


def _timed(fn: Callable[[], object], repeat: int) -> tuple[float, object]:
    best = float("inf")
    out: object = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def bench_rows(repeat: int = 3) -> list[tuple[str, float, str]]:
    """(what, best seconds of ``repeat``, result) for reading each kind of shared file."""
    from lsn.data import data_path
    from lsn.io import bag, cloud, images, pcd

    leg = ("laser", "leg_tracker")
    office = data_path("rgbd", "pcl", "office1.pcd")
    cloud.read_cloud(office)  # import Open3D outside the timing
    rows: list[tuple[str, float, str]] = []

    def legs() -> tuple[int, int]:
        pairs = [
            p
            for i in (1, 2, 3, 4, 6, 7)
            for p in bag.read_labelled_scans(data_path(*leg, f"positive_{i}_extracted.bag"))
        ]
        return len(pairs), sum(len(p[1]) for p in pairs)

    t, (n, k) = _timed(legs, repeat)
    rows.append(("six positive leg bags: read_labelled_scans", t, f"{n} scans, {k} legs"))
    t, scans = _timed(
        lambda: bag.read_scans(data_path(*leg, "demo_stationary_simple_environment.bag"), "/scan"), repeat
    )
    rows.append(("demo bag: read_scans /scan", t, f"{len(scans)} scans"))
    zpath = data_path("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")
    t, pairs = _timed(lambda: bag.read_scans_with_tracks(zpath, "/scan_base2", "/ground_truth_people_tracks"), repeat)
    rows.append(("benchmark bag (cached unzip): read_scans_with_tracks", t, f"{len(pairs)} scans"))
    t, c = _timed(lambda: cloud.read_cloud(office, organized=True), repeat)
    rows.append(("office1.pcd organized (Open3D LZF)", t, f"{c.points.shape}"))
    t, c = _timed(lambda: pcd.read_pcd(office, organized=True, use_open3d=False), 1)
    rows.append(("office1.pcd organized (Python LZF)", t, f"{c.points.shape}"))
    folder = data_path("voxel", "dybedal")
    t, listed = _timed(lambda: images.list_labelled_images(folder), repeat)
    rows.append(("voxel folders: list_labelled_images", t, f"{len(listed)} images"))
    t, _ = _timed(lambda: [images.read_gray_image(p) for p, _ in listed[:1000]], 1)
    rows.append(("voxel images: read_gray_image x 1000", t, f"{t:.2f} ms/image"))
    return rows


def _bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--repeat", type=positive_int, default=3, help="take the best of this many runs (default 3)")


def _bench(args: argparse.Namespace) -> int:
    for what, seconds, result in bench_rows(args.repeat):
        print(f"{seconds * 1000:9.1f} ms  {what}  ({result})")
    return 0


COMMANDS = [
    Command("info", None, "describe a bag (topics, types, counts), a point cloud, an image or an lsn model file", _info_args, _info),
    Command("bench", "io", "time lsn.io on the shared recordings (bags, clouds, images)", _bench_args, _bench),
]
