"""Simulated sequences: a world in time, a sensor, frames written to a folder.

A *world* is any callable ``world(t) -> Scene`` giving the scene at time ``t``
(s). :func:`render_sequence` renders it with one sensor kind; :func:`write_sequence`
writes the frames in the formats :mod:`lsn.io` reads, plus ``manifest.json``:

* ``rgbd``: ``frame_NNNNNN.pcd`` (organized 640x480 cloud in the camera frame,
  NaN kept, class colours, ``label`` = person id) and ``frame_NNNNNN_labels.npz``
  (``person_id``, ``object_class``, ``mixed``, each (h, w));
* ``multi``: the same per wall sensor, ``frame_NNNNNN_sS.pcd`` / ``..._sS_labels.npz``;
* ``laser``: ``scans.bag`` (ROS 1, ``sensor_msgs/LaserScan`` on ``/scan``) and
  ``scan_labels.npz`` (``person_id``, ``object_class``, ``mixed``, each (n_frames, n_beams)).

The manifest holds the package version, the config, the seed, the sensor
poses (sensor -> world, 4x4) and per frame the stamp, the files and every
person's ground truth with the fraction each sensor saw.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from lsn import __version__
from lsn.config import field, to_dict
from lsn.errors import InputError, OutputError
from lsn.io.bag import write_scans
from lsn.io.cloud import write_cloud
from lsn.io.tables import write_json
from lsn.sim.camera import (
    KINECT_V1,
    KINECT_V2,
    DepthCamera,
    DepthCameraConfig,
    DepthSensorRig,
    robot_camera_pose,
    room_corner_poses,
)
from lsn.sim.frames import LaserFrame, MultiDepthFrame, RGBDFrame
from lsn.sim.laser import SICK_LMS200, Laser2D, LaserConfig
from lsn.sim.motion import PeopleTrack, random_path, random_walkers
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import ROOM_KINDS, make_scene
from lsn.sim.scene import ObjectClass, PersonTruth, Scene

log = logging.getLogger(__name__)

World = Callable[[float], Scene]
Frame = RGBDFrame | LaserFrame | MultiDepthFrame

SCENE_KINDS = ROOM_KINDS  # the room kinds of lsn.sim.rooms
SENSORS = ("rgbd", "laser", "multi")


@dataclass(frozen=True)
class SequenceConfig:
    """What ``lsn simulate`` renders: the world, the sensor and the timing."""

    scene: str = field("office", description=f"scene kind, one of {', '.join(SCENE_KINDS)}")
    sensor: Literal["rgbd", "laser", "multi"] = field("rgbd", description="rgbd camera, 2D laser, or fixed wall depth sensors")
    n_frames: int = field(10, description="number of frames")
    n_people: int = field(3, description="number of people in the scene")
    motion: Literal["walking", "static"] = field(
        "walking", description="people walk random free paths, or stand and sit still in the room's mix of poses"
    )
    seed: int = field(0, description="seed of the scene, the motion and the sensor noise")
    frame_rate: float = field(10.0, description="frames per second")
    sensor_speed: float = field(
        0.0, description="speed of the robot carrying the rgbd camera or laser, straight towards the people (m/s)"
    )
    camera: DepthCameraConfig = field(default_factory=lambda: KINECT_V1, description="the rgbd camera")
    camera_height: float = field(1.1, description="height of the rgbd camera's optical centre (m)")
    camera_tilt_deg: float = field(10.0, description="downward pitch of the rgbd camera (deg)")
    laser: LaserConfig = field(default_factory=lambda: SICK_LMS200, description="the 2D laser")
    wall_sensor: DepthCameraConfig = field(default_factory=lambda: KINECT_V2, description="the fixed wall depth sensors")
    n_wall_sensors: int = field(3, description="number of wall sensors (1-4) for sensor = multi")
    cloud_format: Literal["pcd", "ply", "npz"] = field("pcd", description="file format of the clouds")

    def __post_init__(self) -> None:
        if self.scene not in SCENE_KINDS:
            raise InputError(f"SequenceConfig.scene must be one of {', '.join(SCENE_KINDS)}, got {self.scene!r}")
        if self.sensor not in SENSORS:
            raise InputError(f"SequenceConfig.sensor must be one of {', '.join(SENSORS)}, got {self.sensor!r}")
        if self.n_frames < 1:
            raise InputError(f"SequenceConfig.n_frames must be >= 1, got {self.n_frames}")
        if self.motion not in ("walking", "static"):
            raise InputError(f"SequenceConfig.motion must be 'walking' or 'static', got {self.motion!r}")
        if self.n_people < 0:
            raise InputError(f"SequenceConfig.n_people must be >= 0, got {self.n_people}")
        if not self.frame_rate > 0:
            raise InputError(f"SequenceConfig.frame_rate must be > 0, got {self.frame_rate}")
        if not 1 <= self.n_wall_sensors <= 4:
            raise InputError(f"SequenceConfig.n_wall_sensors must be 1-4, got {self.n_wall_sensors}")


# ----------------------------------------------------------------------------- a world in time
def default_world(config: SequenceConfig, rng: np.random.Generator) -> World:
    """The world ``lsn simulate`` renders for ``config`` (:mod:`lsn.sim.rooms`, :mod:`lsn.sim.motion`).

    ``motion="walking"``: a furnished empty room of the kind with ``n_people`` walking
    random free paths (they stop at their last waypoint); ``"static"``: a room from
    :func:`lsn.sim.rooms.make_scene` with ``n_people`` in its mix of poses (standing,
    sitting, groups...), still.
    """
    room = config.scene.removesuffix("_empty")
    if config.motion == "static" or config.n_people == 0:
        scene = make_scene(room, rng, n_people=config.n_people) if config.n_people else make_scene(f"{room}_empty", rng)
        return lambda t: scene
    base = make_scene(f"{room}_empty", rng)
    for n_waypoints in (4, 3, 2):  # a crowded floor may not hold long paths
        try:
            walkers = random_walkers(rng, base, config.n_people, n_waypoints=n_waypoints, end="stay")
            break
        except InputError:
            log.debug("no free paths of %d waypoints in the %s", n_waypoints, room)
    else:
        raise InputError(f"default_world: no free floor for {config.n_people} walkers in the {room}")
    track = PeopleTrack(walkers)
    return lambda t: track.scene_at(base, t)


def sensor_start(scene: Scene, rng: np.random.Generator, *, keep_away: float = 1.0) -> tuple[np.ndarray, float]:
    """Where the robot sensor starts: a free floor point and the yaw facing the people.

    The sensor looks at a random person and those within 4 m of them (their centroid; the
    scene's centre when there is nobody): of a few free floor points ``keep_away`` m from
    every person, the one whose distance to that centroid is nearest 3 m (or the group's
    spread plus 1.5 m, at most 6 m).
    """
    people = np.array([p.position[:2] for p in scene.people]).reshape(-1, 2)
    if len(people):
        anchor = people[int(rng.integers(len(people)))]
        group = people[np.linalg.norm(people - anchor, axis=1) <= 4.0]
        target = group.mean(axis=0)
        spread = float(np.max(np.linalg.norm(group - target, axis=1)))
    else:
        target = (np.asarray(scene.bounds_min[:2]) + scene.bounds_max[:2]) / 2
        spread = 0.0
    distance = min(max(3.0, spread + 1.5), 6.0)
    best, best_err = None, math.inf
    for _ in range(30):
        try:
            p = random_path(rng, scene, 2, clearance=0.5, min_leg=0.0)[0]
        except InputError:
            break
        if len(people) and np.min(np.linalg.norm(people - p, axis=1)) < keep_away:
            continue
        err = abs(float(np.linalg.norm(target - p)) - distance)
        if err < best_err:
            best, best_err = p, err
    if best is None:
        log.warning("no free floor point away from the people for the sensor; using a corner of the scene")
        best = np.asarray(scene.bounds_min[:2], dtype=np.float64) + 0.3
    d = target - best
    return best, math.atan2(d[1], d[0])


# ----------------------------------------------------------------------------- rendering
def render_sequence(config: SequenceConfig, world: World | None = None) -> Iterator[Frame]:
    """Render ``config.n_frames`` frames of ``world`` (default :func:`default_world`) with the configured sensor.

    The robot sensors (rgbd, laser) start on a free floor point about 3 m from the people,
    facing them, and drive ``sensor_speed`` m/s along that heading; the wall sensors sit in the upper
    corners of the scene's bounds looking at its centre.
    """
    rng = np.random.default_rng(config.seed)
    world_rng, sensor_rng, noise_rng = rng.spawn(3)
    world = default_world(config, world_rng) if world is None else world
    first = world(0.0)
    start, yaw = sensor_start(first, sensor_rng)
    heading = np.array([math.cos(yaw), math.sin(yaw)])
    camera = DepthCamera(config.camera)
    laser = Laser2D(config.laser)
    rig = DepthSensorRig(room_corner_poses(first, config.n_wall_sensors), config.wall_sensor) \
        if config.sensor == "multi" else None
    for i in range(config.n_frames):
        t = i / config.frame_rate
        scene = first if i == 0 else world(t)
        caster = RayCaster(scene)
        x, y = start + heading * config.sensor_speed * t
        if config.sensor == "rgbd":
            pose = robot_camera_pose(x, y, yaw, config.camera_height, math.radians(config.camera_tilt_deg))
            yield camera.render(caster, pose, noise_rng, stamp=t)
        elif config.sensor == "laser":
            yield laser.render(caster, laser.pose_at(x, y, yaw), noise_rng, stamp=t)
        elif rig is not None:
            yield rig.render(caster, noise_rng, stamp=t)


def _person_json(p: PersonTruth, visible: list[float]) -> dict:
    return {
        "person_id": int(p.person_id),
        "pose": p.pose,
        "position": [float(v) for v in p.position],
        "height": float(p.height),
        "standing_height": float(p.standing_height),
        "box_min": [float(v) for v in p.box_min],
        "box_max": [float(v) for v in p.box_max],
        "yaw": float(p.yaw),
        "visible_fraction": visible,
    }


def _prepare_out(out_dir: Path, overwrite: bool) -> None:
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: exists and is not a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not overwrite:
        raise OutputError(f"{out_dir}: folder is not empty; choose another or pass overwrite (--overwrite)")
    out_dir.mkdir(parents=True, exist_ok=True)


def _write_depth(out_dir: Path, stem: str, frame: RGBDFrame, fmt: str, overwrite: bool) -> dict:
    cloud = out_dir / f"{stem}.{fmt}"
    colors = frame.colors.astype(np.float64) / 255.0 if frame.colors is not None else None
    write_cloud(cloud, frame.points, colors, frame.person_id, overwrite=overwrite)
    labels = out_dir / f"{stem}_labels.npz"
    if labels.exists() and not overwrite:
        raise InputError(f"{labels}: exists; pass overwrite")
    np.savez_compressed(labels, person_id=frame.person_id, object_class=frame.object_class,
                        mixed=frame.mixed if frame.mixed is not None else np.zeros(frame.person_id.shape, bool))
    return {"cloud": cloud.name, "labels": labels.name, "pose": frame.pose.tolist(),
            "n_points": int(frame.valid.sum())}


def write_sequence(
    config: SequenceConfig,
    out_dir: str | Path,
    *,
    overwrite: bool = False,
    world: World | None = None,
) -> Path:
    """Render a sequence and write it to ``out_dir`` (see the module docstring for the layout).

    Refuses a non-empty ``out_dir`` unless ``overwrite`` (files of the same names are then
    replaced; others are left alone). Returns the path of ``manifest.json``.
    """
    out = Path(out_dir)
    _prepare_out(out, overwrite)
    frames_json: list[dict] = []
    scans, laser_pid, laser_cls, laser_mixed = [], [], [], []
    poses: list[list] = []
    for i, frame in enumerate(render_sequence(config, world)):
        entry: dict = {"index": i, "stamp": frame.stamp}
        if isinstance(frame, RGBDFrame):
            entry.update(_write_depth(out, f"frame_{i:06d}", frame, config.cloud_format, overwrite))
            vis = [[frame.visible_fraction.get(p.person_id, 0.0)] for p in frame.people]
        elif isinstance(frame, MultiDepthFrame):
            entry["sensors"] = [_write_depth(out, f"frame_{i:06d}_s{s}", f, config.cloud_format, overwrite)
                                for s, f in enumerate(frame.frames)]
            vis = [[f.visible_fraction.get(p.person_id, 0.0) for f in frame.frames] for p in frame.people]
        else:
            scans.append(frame.scan)
            laser_pid.append(frame.person_id)
            laser_cls.append(frame.object_class)
            laser_mixed.append(frame.mixed)
            entry["pose"] = frame.pose.tolist()
            entry["scan_index"] = i
            vis = [[frame.visible_fraction.get(p.person_id, 0.0)] for p in frame.people]
        entry["people"] = [_person_json(p, v) for p, v in zip(frame.people, vis)]
        frames_json.append(entry)
        poses.append(frame.pose.tolist() if not isinstance(frame, MultiDepthFrame) else [f.pose.tolist() for f in frame.frames])
        log.info("frame %d/%d", i + 1, config.n_frames)
    files: dict[str, str] = {}
    if scans:
        write_scans(out / "scans.bag", "/scan", scans, overwrite=overwrite)
        labels = out / "scan_labels.npz"
        if labels.exists() and not overwrite:
            raise InputError(f"{labels}: exists; pass overwrite")
        np.savez_compressed(labels, person_id=np.stack(laser_pid), object_class=np.stack(laser_cls),
                            mixed=np.stack(laser_mixed))
        files = {"scans": "scans.bag", "topic": "/scan", "labels": labels.name}
    manifest = {
        "lsn_version": __version__,
        "kind": "lsn.sim sequence",
        "seed": config.seed,
        "sensor": config.sensor,
        "config": to_dict(config),
        "object_classes": {c.name: int(c) for c in ObjectClass},
        "frame_convention": "rgbd/multi clouds in the optical frame (x right, y down, z forward); "
                            "laser scans in the laser frame (x forward, y left); poses are sensor -> world (z up)",
        "files": files,
        "frames": frames_json,
    }
    # Strict JSON: a non-finite value (e.g. an LMS200's inf no-return range) is written as null.
    return write_json(out / "manifest.json", manifest)
