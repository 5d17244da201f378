"""Simulated multi-sensor depth sequences: ceiling Kinect v2 rigs over furnished rooms (the voxel paper's setup).

The sequences are :class:`lsn.io.sequence.DepthSequence` objects, written and read by
:mod:`lsn.io.sequence`.
"""

from __future__ import annotations

import numpy as np

from lsn.errors import InputError
from lsn.io.sequence import DepthSequence
from lsn.sim.camera import KINECT_V2, DepthCameraConfig, DepthSensorRig, camera_pose_looking_at
from lsn.sim.motion import PeopleTrack, Stander, random_path
from lsn.sim.people import sample_body
from lsn.sim.rooms import make_scene


def ceiling_sensor_poses(bounds_min: np.ndarray, bounds_max: np.ndarray, n: int = 6, ring: float = 0.45,
                         aim: float = 0.12) -> list[np.ndarray]:
    """``n`` sensor -> floor poses 0.1 m under the ceiling on a ring round the room centre, tilted across the room.

    Parameters
    ----------
    bounds_min, bounds_max : ndarray of shape (3,)
        The room (floor frame); the ceiling is at ``bounds_max[2]``.
    n : int
    ring : float
        Radius of the ring as a fraction of the room's smaller width.
    aim : float
        Each sensor aims at the floor this fraction of the width past the centre.

    Returns
    -------
    list of ndarray of shape (4, 4)
    """
    lo, hi = np.asarray(bounds_min, float), np.asarray(bounds_max, float)
    c = 0.5 * (lo + hi)
    half = 0.5 * float(min(hi[0] - lo[0], hi[1] - lo[1]))
    poses = []
    for k in range(n):
        u = np.array([np.cos(2 * np.pi * k / n), np.sin(2 * np.pi * k / n)])
        eye = np.r_[c[:2] + 2 * ring * half * u, float(hi[2]) - 0.1]
        poses.append(camera_pose_looking_at(eye, np.r_[c[:2] - 2 * aim * half * u, 0.0]))
    return poses


def simulate_sequence(
    n_frames: int, max_people: int, seed: int, n_sensors: int = 6, camera: DepthCameraConfig | None = None
) -> DepthSequence:
    """A simulated sequence of :mod:`lsn.sim`: ``n_sensors`` ceiling Kinect v2 over a furnished 10 x 10 m laboratory.

    The laboratory (``make_scene("laboratory_empty")``, workbenches, shelves, door frames)
    is drawn once; each frame holds 0..``max_people`` people (drawn per frame) standing,
    or carrying a box at random free floor spots at least 1 m apart.

    Parameters
    ----------
    n_frames, max_people, seed : int
    n_sensors : int
    camera : DepthCameraConfig, optional
        Sensor model (default :data:`lsn.sim.camera.KINECT_V2`, 512 x 424).

    Returns
    -------
    DepthSequence
        With ``person_ids`` and ``truth`` (rows x, y, height, id; NaN padded to ``max_people``).
    """
    if n_frames < 1 or max_people < 0 or n_sensors < 1:
        raise InputError(f"simulate_sequence: need n_frames >= 1, max_people >= 0, n_sensors >= 1, "
                         f"got {n_frames}, {max_people}, {n_sensors}")
    rng = np.random.default_rng(seed)
    base = make_scene("laboratory_empty", rng, size=(10.0, 10.0))
    rig = DepthSensorRig(ceiling_sensor_poses(base.bounds_min, base.bounds_max, n_sensors), camera or KINECT_V2)
    clouds, ids, truth = [], [], []
    for k in range(n_frames):
        agents: list[Stander] = []
        for j in range(int(rng.integers(0, max_people + 1))):
            for _ in range(200):
                try:
                    spot = random_path(rng, base, 2, min_leg=0.1)[0]
                except InputError:  # no second waypoint this time: draw again
                    continue
                if all(np.linalg.norm(spot - a.position) >= 1.0 for a in agents):
                    break
            else:
                break  # the floor is full: fewer people in this frame
            pose = str(rng.choice(["standing", "standing", "carrying"]))
            agents.append(Stander(j, sample_body(rng), spot, float(rng.uniform(0, 2 * np.pi)), pose))
        frame = rig.render(PeopleTrack(agents).scene_at(base, 0.0), rng, stamp=float(k), visibility=False)
        clouds.append(np.stack(frame.points).astype(np.float32))
        ids.append(np.stack([f.person_id for f in frame.frames]).astype(np.int32))
        rows = np.full((max_people, 4), np.nan)
        for r, p in enumerate(frame.people):
            rows[r] = (p.position[0], p.position[1], p.height, p.person_id)
        truth.append(rows)
    return DepthSequence(np.stack(rig.poses), np.stack(clouds), np.stack(ids), np.stack(truth))
