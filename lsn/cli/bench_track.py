"""Speed of the tracker: milliseconds a frame for N simulated people, and ``lsn track laser`` scans/s on a bag.

The tracker-only figure feeds :class:`lsn.tracking.PeopleTracking` (tracker and static map)
with ``n_people`` people walking straight lines plus three static clutter detections a frame
(positions with 5 cm noise); the end-to-end figure runs what ``lsn track laser --json`` runs
(bag reading, detection, tracking, JSON lines into /dev/null).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path
from typing import Any

import numpy as np

BENCH_BAG = ("laser", "leg_tracker_benchmarks", "person_following_outdoor_1.bag.zip")


def tracker_ms(n_people: int = 10, n_frames: int = 2000, seed: int = 0) -> dict[str, float]:
    """Milliseconds a frame of the tracker (and static map) for ``n_people`` walking people, with their heights (the
    voxel rig's case: the heights add to the association's cost)."""
    from lsn.tracking.people import Measurements, PeopleTracking

    rng = np.random.default_rng(seed)
    start = rng.uniform(-5, 5, (n_people, 2))
    vel = rng.normal(0, 1.0, (n_people, 2))
    clutter = rng.uniform(-5, 5, (3, 2))
    heights = np.concatenate([rng.uniform(1.5, 1.95, n_people), np.full(3, 1.2)])
    frames = []
    for k in range(n_frames):
        t = 0.1 * k
        pos = start + vel * (t % 20.0)
        xy = np.concatenate([pos, clutter]) + rng.normal(0, 0.05, (n_people + 3, 2))
        pts = np.concatenate([xy + rng.normal(0, 0.05, (len(xy), 2)) for _ in range(8)])
        h = heights + rng.normal(0, 0.02, len(heights))
        frames.append((Measurements(xy, rng.uniform(0.5, 1.0, len(xy)), points=pts, height=h), t))
    tracking = PeopleTracking()
    t0, c0 = time.perf_counter(), time.process_time()
    n_tracks = 0
    for m, t in frames:
        n_tracks += len(tracking.step(m, t))
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    return {"people": n_people, "frames": n_frames, "ms_per_frame": 1e3 * dt / n_frames,
            "cpu_ms_per_frame": 1e3 * dc / n_frames, "confirmed_tracks_per_frame": n_tracks / n_frames}


def laser_scans_per_s(bag: str | Path, topic: str) -> dict[str, float]:
    """Scans per second of ``lsn track laser BAG --topic TOPIC --json > /dev/null`` (the run function, in process)."""
    from lsn.cli.track import laser_detector
    from lsn.tracking.recording import laser_tracking_config, track_laser_bag

    det = laser_detector(None, None)
    cfg = laser_tracking_config(True)  # what lsn track laser runs without --fixed-frame
    t0, c0 = time.perf_counter(), time.process_time()
    n = 0
    with open(os.devnull, "w") as out:
        for f in track_laser_bag(bag, topic, det, config=cfg):
            out.write(json.dumps(f.to_json()) + "\n")
            n += 1
    dt, dc = time.perf_counter() - t0, time.process_time() - c0
    return {"scans": n, "seconds": dt, "scans_per_s": n / dt, "cpu_seconds": dc}


def bench(bag: str | Path | None, topic: str, n_people: int = 10, n_frames: int = 2000) -> dict[str, Any]:
    """Both measurements; the bag defaults to the shared person-following benchmark (skipped when absent)."""
    from lsn.data import data_dir

    out: dict[str, Any] = {"tracker": tracker_ms(n_people, n_frames)}
    path = Path(bag) if bag is not None else data_dir().joinpath(*BENCH_BAG)
    if path.exists():
        out["track_laser"] = laser_scans_per_s(path, topic) | {"bag": path.name, "topic": topic}
    out["load_average_1min"] = os.getloadavg()[0]
    out["cpu_count"] = os.cpu_count()
    return out


def describe(result: dict[str, Any]) -> str:
    """A few human-readable lines of a :func:`bench` result."""
    t = result["tracker"]
    lines = [f"tracker: {t['ms_per_frame']:.3f} ms a frame ({t['cpu_ms_per_frame']:.3f} ms CPU) for {t['people']} people "
             f"(+3 static clutter detections), {t['frames']} frames"]
    if "track_laser" in result:
        e = result["track_laser"]
        lines.append(f"lsn track laser --json: {e['scans_per_s']:.0f} scans/s end to end ({e['scans']} scans of "
                     f"{e['bag']}:{e['topic']} in {e['seconds']:.1f} s)")
    lines.append(f"load average {result['load_average_1min']:.1f} on {result['cpu_count']} CPUs")
    return "\n".join(lines)
