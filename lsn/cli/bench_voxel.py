"""Speed of the voxel detector end to end: merge, cluster, flatten, classify (frames/s, ms per stage, memory).

Frames come from :func:`lsn.sim.multi.simulate_sequence` (lsn.sim lab, six ceiling Kinect v2,
512 x 424 each, so about 0.67 M returns a frame), rendered once before timing.
"""

from __future__ import annotations

import copy
import dataclasses
import resource
import sys
import time
import tracemalloc
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.sim.multi import simulate_sequence
from lsn.voxel.detector import VoxelCnnDetector


@dataclass(frozen=True)
class BenchConfig:
    """What ``lsn bench voxel`` measures."""

    frames: int = field(3, description="distinct simulated frames (rendered once, before timing)")
    repeats: int = field(10, description="passes over the frames while timing")
    sensors: int = field(6, description="ceiling Kinect v2 sensors")
    max_people: int = field(4, description="people per frame, 0..this")
    seed: int = field(0, description="seed of the simulated frames")
    threads: int | None = field(
        None, description="torch CPU threads of the classify stage (None: the detector's VoxelDetectorConfig.threads; 0: torch's own)"
    )


def run_bench(detector: VoxelCnnDetector, config: BenchConfig | None = None) -> dict[str, object]:
    """Time the detector on simulated frames.

    Returns
    -------
    dict
        ``frames_per_second``, ``ms_per_stage`` (merge, cluster, flatten, classify, total: means
        over frames, wall clock), ``cpu_ms_per_stage`` (the same in process CPU time), ``ms_total_p95``, ``points_per_frame``, ``candidates_per_frame``,
        ``peak_traced_mb`` (Python allocations of one frame, tracemalloc), ``max_rss_mb``,
        ``cpu_ms_per_frame`` and ``frames_per_cpu_second`` (process CPU time: on a shared machine
        the wall-clock rate falls with the load, the CPU time much less), ``floor`` and ``threads``
        (the floor frame and the thread setting timed, in words).
    """
    config = config or BenchConfig()
    if config.threads is not None:  # on a copy: the caller's detector keeps its config
        detector = copy.copy(detector)
        detector.config = dataclasses.replace(detector.config, threads=config.threads)
    threads = detector.config.threads
    seq = simulate_sequence(config.frames, config.max_people, config.seed, n_sensors=config.sensors)
    frames = [seq.frame(k) for k in range(seq.n_frames)]
    poses = list(seq.poses)
    n_points = float(np.mean([sum(int(np.isfinite(c[..., 0]).sum()) for c in f) for f in frames]))
    detector.analyse(frames[0], poses)  # warm-up: imports, allocations, torch kernels
    stages: dict[str, list[float]] = {"merge": [], "cluster": [], "flatten": [], "classify": []}
    cpu_stages: dict[str, list[float]] = {k: [] for k in stages}
    totals, cpu, n_cand = [], [], []
    for _ in range(config.repeats):
        for f in frames:
            c0, t0 = time.process_time(), time.perf_counter()
            res = detector.analyse(f, poses)
            totals.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
            for k in stages:
                stages[k].append(res.seconds[k])
                cpu_stages[k].append(res.cpu_seconds[k])
            n_cand.append(len(res.candidates))
    tracemalloc.start()
    detector.analyse(frames[0], poses)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    rss_mb = rss / (1024 * 1024) if sys.platform == "darwin" else rss / 1024
    ms = {k: 1000 * float(np.mean(v)) for k, v in stages.items()}
    ms["total"] = 1000 * float(np.mean(totals))
    cpu_ms = {k: 1000 * float(np.mean(v)) for k, v in cpu_stages.items()}
    cpu_ms["total"] = 1000 * float(np.mean(cpu))
    return {
        "frames_per_second": 1.0 / float(np.mean(totals)),
        "ms_per_stage": ms,
        "cpu_ms_per_stage": cpu_ms,
        "ms_total_p95": 1000 * float(np.percentile(totals, 95)),
        "cpu_ms_per_frame": 1000 * float(np.mean(cpu)),
        "frames_per_cpu_second": 1.0 / float(np.mean(cpu)),
        "timed_frames": len(totals),
        "sensors": config.sensors,
        "points_per_frame": n_points,
        "candidates_per_frame": float(np.mean(n_cand)),
        "peak_traced_mb": peak / 1e6,
        "max_rss_mb": rss_mb,
        "floor": "given: every sensor's pose (sensor -> floor) from the simulator",
        "threads": (f"{threads} torch thread(s) in the classify stage" if threads else "torch's own setting")
        + (" (the detector's default, as `lsn detect voxel`)" if config.threads is None else " (--threads)"),
    }
