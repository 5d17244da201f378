"""Speed of the simulated sensors: ``python -m lsn.cli.bench_sim``.

Prints the median and best wall-clock time (ms) over ``--repeat`` runs of:
building the ray-casting BVH of a scene instant, ray casting a 640x480 Kinect v1
frame (the cast alone; the whole frame with noise, dropouts, labels and visible
fractions from a moving camera, and from a still one that reuses its hits on the
static objects; without visible fractions; with the colour image), 2D laser
scans, and three Kinect v2 wall sensors, for an office with three people. Also
compares Open3D thread counts. Each row gives the median and best wall-clock time and
the median CPU time of the process (all its threads): on a machine shared with
other jobs the CPU time is the honest figure, an upper bound of the wall time on
an idle machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable

import numpy as np
import open3d as o3d

from lsn.cli import non_negative_int, positive_int
from lsn.sim.camera import KINECT_V1, DepthCamera, DepthSensorRig, robot_camera_pose, room_corner_poses
from lsn.sim.laser import LEG_TRACKER_SCANNER, Laser2D
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import make_scene
from lsn.sim.scene import Scene


def office_with_people(seed: int = 0) -> tuple[Scene, tuple[float, float, float]]:
    """The benchmark scene: a furnished office with three people (standing, walking, sitting).

    Returns the scene and a robot camera's (x, y, yaw) on its free floor, facing the people's
    centroid, from where the camera sees each person at least 30 % (the first of a few tries).
    """
    from lsn.sim.motion import random_path

    rng = np.random.default_rng(seed)
    scene = make_scene("office", rng, poses=("standing", "walking", "sitting"))
    centroid = np.mean([p.position[:2] for p in scene.people], axis=0)
    cam = DepthCamera(dataclasses.replace(KINECT_V1, colors=False))
    caster = RayCaster(scene)
    best, best_score = None, -1.0
    for _ in range(30):
        xy = random_path(rng, scene, 2, clearance=0.5, min_leg=0.0)[0]
        if min(np.linalg.norm(p.position[:2] - xy) for p in scene.people) < 1.0:
            continue
        yaw = math.atan2(*(centroid - xy)[::-1])
        frame = cam.render(caster, robot_camera_pose(xy[0], xy[1], yaw, 1.1, math.radians(10)), rng)
        score = min(frame.visible_fraction.values())
        if score > best_score:
            best, best_score = (float(xy[0]), float(xy[1]), yaw), score
        if score >= 0.3:
            break
    if best is None:
        raise RuntimeError("no free floor for the benchmark camera")
    return scene, best


def _time(fn: Callable[[], object], repeat: int) -> tuple[float, float, float]:
    """Median and best wall-clock ms, and median CPU ms (all threads of this process) of ``fn()``.

    On a shared machine the wall clock includes waiting for other processes; the CPU time
    does not, and bounds the wall time of an otherwise idle machine from above.
    """
    fn()  # warm up
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append((time.perf_counter() - t0) * 1000.0)
        cpu.append((time.process_time() - c0) * 1000.0)
    return statistics.median(wall), min(wall), statistics.median(cpu)


def run(repeat: int = 20, seed: int = 0) -> list[tuple[str, float, float, float]]:
    """Time every case; returns (name, median wall ms, best wall ms, median CPU ms) rows."""
    scene, (x, y, yaw) = office_with_people(seed)
    rng = np.random.default_rng(seed)
    pose = robot_camera_pose(x, y, yaw, 1.1, math.radians(10))
    caster = RayCaster(scene)
    cam = DepthCamera(dataclasses.replace(KINECT_V1, colors=False))
    cam_rgb = DepthCamera(KINECT_V1)
    laser = Laser2D()
    lpose = laser.pose_at(x, y, yaw)
    rig = DepthSensorRig(room_corner_poses(scene, 3))
    n_tri = sum(len(o.mesh.triangles) for o in scene.objects)
    seen = cam.render(caster, pose, rng)
    people = ", ".join(f"{k}: {v:.2f}" for k, v in sorted(seen.visible_fraction.items()))
    # a moving camera: a new pose every frame (more poses than the camera caches)
    moving = [robot_camera_pose(x, y, yaw + math.radians(0.1 * i), 1.1, math.radians(10)) for i in range(64)]
    step = iter(range(10**9))
    leg = Laser2D(LEG_TRACKER_SCANNER)
    rows = [
        (f"(scene check: {int(seen.valid.sum())} points, {int((seen.person_id >= 0).sum())} on people; visible {people})",
         0.0, 0.0, 0.0),
        (f"BVH build ({len(scene.objects)} objects, {n_tri} triangles)", *_time(lambda: RayCaster(scene), repeat)),
        ("Kinect v1 640x480: ray cast only", *_time(lambda: cam._cache_pose(pose) or caster.cast_packed(cam._rays), repeat)),
        ("Kinect v1 frame, moving camera (BVH build + cast + model)",
         *_time(lambda: cam.render(scene, moving[next(step) % 64], rng), repeat)),
        ("Kinect v1 frame, still camera (static hits reused)", *_time(lambda: cam.render(scene, pose, rng), repeat)),
        ("Kinect v1 frame, still camera, no reuse", *_time(lambda: cam.render(caster, pose, rng, reuse_static=False), repeat)),
        ("Kinect v1 frame, moving camera, no visible fractions",
         *_time(lambda: cam.render(caster, moving[next(step) % 64], rng, visibility=False), repeat)),
        ("Kinect v1 frame, moving camera, with colour image",
         *_time(lambda: cam_rgb.render(caster, moving[next(step) % 64], rng), repeat)),
        ("LMS200 scan (361 beams x 3 sub-rays)", *_time(lambda: laser.render(caster, lpose, rng), repeat)),
        ("leg_tracker scan (768 beams x 9 sub-rays, nearest surface)", *_time(lambda: leg.render(caster, lpose, rng), repeat)),
        ("3 Kinect v2 wall sensors 512x424 (one rig, still)", *_time(lambda: rig.render(caster, rng), repeat)),
    ]
    for nt in (1, 2):
        single = RayCaster(scene, nthreads=nt)
        rows.append((f"Kinect v1 frame, moving camera, Open3D nthreads={nt}",
                     *_time(lambda s=single: cam.render(s, moving[next(step) % 64], rng), repeat)))
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the benchmark table."""
    p = argparse.ArgumentParser(prog="python -m lsn.cli.bench_sim", description=__doc__.splitlines()[0])
    p.add_argument("--repeat", type=positive_int, default=20, help="timed runs per case")
    p.add_argument("--seed", type=non_negative_int, default=0)
    args = p.parse_args(argv)
    print(f"lsn.sim bench: Open3D {o3d.__version__}, numpy {np.__version__}, {platform.processor() or platform.machine()}, "
          f"{len(os.sched_getaffinity(0))} cores, load average {os.getloadavg()[0]:.1f}; {args.repeat} runs (ms)")
    print(f"  threads: Open3D ray casting with nthreads={RayCaster([]).nthreads} (0: all cores, as `lsn simulate`) "
          "except the last two rows; floor: none (the simulator knows every sensor's pose)")
    print(f"  {'case':55s} {'median':>8s} {'best':>8s} {'CPU':>8s}")
    for name, med, best, cpu in run(args.repeat, args.seed):
        print(f"  {name:55s} {med:8.1f} {best:8.1f} {cpu:8.1f}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
