"""Speed of the LSN detector: median milliseconds per stage and end to end, peak memory.

One detector (model loaded once), a warm-up, then ``repeat`` runs on the same frame; the
figures are medians. Peak memory is measured on one extra run with ``tracemalloc`` (the
Python and numpy allocations of a detect call) and, for the whole process, ``ru_maxrss``.
"""

from __future__ import annotations

import math
import resource
import time
import tracemalloc
from typing import Any

import numpy as np

from lsn.io.frames import RGBDFrame
from lsn.rgbd.detector import STAGES, SurfaceNormalDetector


def simulated_frame(seed: int = 0) -> tuple[RGBDFrame, str]:
    """The fixed simulated frame of ``lsn bench rgbd``: a 640x480 Kinect v1 view of an office with three people.

    Returns
    -------
    frame : RGBDFrame
        With the scene's truth (``frame.people``), without visible fractions.
    description : str
    """
    from lsn.sim.camera import DepthCamera, robot_camera_pose
    from lsn.sim.rooms import make_scene

    rng = np.random.default_rng(seed)
    scene = make_scene("office", rng, poses=["standing", "walking", "sitting"])
    centre = np.mean([p.position[:2] for p in scene.people], axis=0)
    lo, hi = np.asarray(scene.bounds_min), np.asarray(scene.bounds_max)
    # the camera stands in the room corner farthest from the people's centre, looking at it
    corners = [np.array([x, y]) for x in (lo[0] + 0.3, hi[0] - 0.3) for y in (lo[1] + 0.3, hi[1] - 0.3)]
    best = max(corners, key=lambda c: float(np.linalg.norm(c - centre)))
    d = centre - best
    yaw = math.atan2(d[1], d[0])
    pose = robot_camera_pose(float(best[0]), float(best[1]), yaw, height=1.1, tilt=math.radians(10.0))
    frame = DepthCamera().render(scene, pose, rng, visibility=False)
    return frame, f"simulated office, 3 people, seed {seed}, 640x480 Kinect v1"


def bench(
    detector: SurfaceNormalDetector,
    cloud: np.ndarray,
    *,
    pose: np.ndarray | None = None,
    auto_floor: bool = False,
    floor_plane: Any = None,
    repeat: int = 30,
    warmup: int = 3,
) -> dict[str, Any]:
    """Time ``detector.detect`` on one frame.

    Returns
    -------
    dict
        ``median_ms``, ``fps``, ``stages_ms`` (median per stage), ``min_ms``, ``cpu_ms`` (median CPU
        time of the process per frame: on a shared machine the wall time also counts waiting), ``peak_traced_mib``,
        ``max_rss_mib``, ``n_people``, ``n_points``, ``repeat``.
    """
    kwargs = {"pose": pose, "auto_floor": auto_floor, "floor_plane": floor_plane}
    for _ in range(warmup):
        people = detector.detect(cloud, **kwargs)
    totals, cpu, stages, stages_cpu = [], [], {s: [] for s in STAGES}, {s: [] for s in STAGES}
    for _ in range(repeat):
        t = time.perf_counter()
        c = time.process_time()
        people = detector.detect(cloud, **kwargs)
        cpu.append((time.process_time() - c) * 1e3)
        totals.append((time.perf_counter() - t) * 1e3)
        for s in STAGES:
            stages[s].append(detector.timings_.get(s, 0.0))
            stages_cpu[s].append(detector.cpu_timings_.get(s, 0.0))
    tracemalloc.start()
    detector.detect(cloud, **kwargs)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    med = float(np.median(totals))
    return {
        "median_ms": med,
        "min_ms": float(np.min(totals)),
        "cpu_ms": float(np.median(cpu)),
        "fps": 1000.0 / med if med > 0 else math.inf,
        "stages_ms": {s: float(np.median(v)) for s, v in stages.items()},
        "stages_cpu_ms": {s: float(np.median(v)) for s, v in stages_cpu.items()},
        "peak_traced_mib": peak / 2**20,
        "max_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "n_people": len(people),
        "n_points": int(np.size(cloud) // 3),
        "repeat": repeat,
    }
