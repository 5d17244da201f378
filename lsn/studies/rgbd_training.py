"""Training data for the LSN detector, captured automatically in simulation as in the paper.

The paper's procedure, done in :mod:`lsn.sim`:

* **negatives**: every cluster of frames of rooms with nobody in them, seen by a Kinect v1
  model from varied robot poses: rooms furnished here (walls, tables, desks, chairs, sofas,
  shelves, cupboards, boxes, bins, plants, pillars, coat stands, whiteboards, door frames,
  the camera often near a side wall so that walls are also seen at grazing angles) and the
  empty variants of :func:`lsn.sim.rooms.make_scene` (office, laboratory, corridor, living
  room, entrance);
* **positives**: the clusters of frames of an otherwise empty room holding only people
  (1-3 people of random build, clothing and pose: standing, walking, running, sitting on a
  chair, bending, crouching, carrying; a sitter's chair is there too). A cluster is
  positive when at least ``label_purity`` of its points lie on a person; clusters of the
  room or of a chair in those frames are negatives too.
* optionally (``n_mixed_frames``, default 0) furnished rooms with people, every cluster
  labelled by its purity; measured, it did not help.

Every frame draws its room size, furniture, people, camera height and tilt from one seeded
``numpy.random.Generator``, so a seed fixes the training set.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.geometry import CameraIntrinsics
from lsn.io.frames import RGBDFrame
from lsn.rgbd.detector import pixel_step_deg
from lsn.sim import furniture
from lsn.sim.camera import KINECT_V1, KINECT_V2, DepthCamera, DepthCameraConfig, robot_camera_pose
from lsn.sim.furniture import footprint_overlaps
from lsn.sim.geometry import box
from lsn.sim.motion import free_floor_obstacles
from lsn.sim.people import POSES, make_person, sample_body
from lsn.sim.rooms import make_scene
from lsn.sim.scene import ObjectClass, Scene, SceneObject

log = logging.getLogger(__name__)


MAX_TRAINING_FRAMES = 100_000
"""Most simulated frames of one kind in a training set (the default set has 840 in all)."""


@dataclass(frozen=True)
class TrainingConfig:
    """How many simulated frames of each kind, and how they vary."""

    n_negative_frames: int = field(240, description="frames of people-free furnished rooms (own layouts)")
    n_room_negative_frames: int = field(200, description="frames of people-free lsn.sim.rooms rooms (office, lab, ...)")
    n_positive_frames: int = field(400, description="frames of empty rooms holding only people")
    n_mixed_frames: int = field(0, description="frames of lsn.sim.rooms rooms with people (clusters labelled by purity)")
    n_placement_frames: int = field(180, description="frames of offices and labs with desk clutter seen from the robot, tripod "
                                    "and elevated placements (Kinect v1 or Xtion): every other one people-free with "
                                    "torso-like clutter, the others with 1-4 people (labelled by purity); the shipped "
                                    "model's 180 halved the single-frame false people of tripod and elevated cameras")
    max_people: int = field(3, description="most people in a positive frame")
    poses: tuple[str, ...] = field(
        ("standing", "standing", "walking", "walking", "running", "sitting", "sitting", "bending", "crouching", "carrying"),
        description="poses drawn for the people (repeats weight them)",
    )
    camera_height: tuple[float, float] = field((0.8, 1.6), description="range of the camera height (m)")
    camera_tilt_deg: tuple[float, float] = field((0.0, 25.0), description="range of the camera's downward tilt (deg)")
    person_distance: tuple[float, float] = field((0.9, 5.0), description="range of horizontal person distances (m)")
    n_furniture: tuple[int, int] = field((4, 10), description="range of furniture items in a negative room")
    sensors: tuple[str, ...] = field(
        (), description="more depth cameras of CAMERAS (xtion, kinect_v2, kinect_v1_qvga) the frames are rendered with: each frame takes "
        "the Kinect v1 or one of these at random (own random stream; none: every frame the Kinect v1, the placement "
        "frames a Kinect v1 or an Xtion)")
    seed: int = field(0, description="seed of everything drawn")

    def __post_init__(self) -> None:
        counts = ("n_negative_frames", "n_room_negative_frames", "n_positive_frames", "n_mixed_frames", "n_placement_frames")
        for name in counts:  # every frame is rendered and kept: a count sizes the run and its memory
            if not 0 <= getattr(self, name) <= MAX_TRAINING_FRAMES:
                raise InputError(f"TrainingConfig.{name} must lie in 0..{MAX_TRAINING_FRAMES}, got {getattr(self, name)}")
        if self.n_negative_frames + self.n_room_negative_frames < 1 or self.n_positive_frames < 1:
            raise InputError("TrainingConfig: need at least one negative and one positive frame")
        if not 1 <= self.max_people <= 20:
            raise InputError(f"TrainingConfig.max_people must lie in 1..20, got {self.max_people}")
        if not self.poses or set(self.poses) - set(POSES):
            raise InputError(f"TrainingConfig.poses must be poses of {', '.join(POSES)}, got {list(self.poses)}")
        for name, low, high in (("camera_height", 0.1, 5.0), ("camera_tilt_deg", -90.0, 90.0),
                                ("person_distance", 0.1, 20.0), ("n_furniture", 0, 50)):
            lo, hi = getattr(self, name)
            if not low <= lo <= hi <= high:
                raise InputError(f"TrainingConfig.{name} must be a range ({low} <= low <= high <= {high}), got {lo}, {hi}")
        if self.seed < 0:
            raise InputError(f"TrainingConfig.seed must be >= 0, got {self.seed}")
        unknown = [n for n in self.sensors if n not in CAMERAS]
        if unknown or len(self.sensors) > 8:
            raise InputError(f"TrainingConfig.sensors must be at most 8 of {sorted(CAMERAS)}, got {list(self.sensors)}")

    @property
    def n_frames(self) -> int:
        """All frames."""
        return (self.n_negative_frames + self.n_room_negative_frames + self.n_positive_frames + self.n_mixed_frames
                + self.n_placement_frames)


def _wall_objects(w: float, d: float) -> list:
    t, h = 0.1, 2.6
    parts = [
        ("floor", ObjectClass.FLOOR, box((-0.5, -0.5, -0.05), (w + 0.5, d + 0.5, 0.0))),
        ("wall_s", ObjectClass.WALL, box((-t, -t, 0.0), (w + t, 0.0, h))),
        ("wall_n", ObjectClass.WALL, box((-t, d, 0.0), (w + t, d + t, h))),
        ("wall_w", ObjectClass.WALL, box((-t, 0.0, 0.0), (0.0, d, h))),
        ("wall_e", ObjectClass.WALL, box((w, 0.0, 0.0), (w + t, d, h))),
    ]
    return [SceneObject(name, cls, mesh) for name, cls, mesh in parts]


def walled_room(w: float, d: float) -> Scene:
    """An empty ``w`` x ``d`` m room, 2.6 m high: its floor and four walls, nothing else."""
    scene = Scene(kind="room", bounds_min=np.zeros(3), bounds_max=np.array([w, d, 2.6]))
    for obj in _wall_objects(w, d):
        scene.add(obj)
    return scene


def _furniture(rng: np.random.Generator, centre: tuple[float, float], yaw: float) -> list:
    kind = rng.choice(
        ["table", "desk", "chair", "office_chair", "sofa", "shelf", "cupboard", "boxes", "bin", "plant",
         "pillar", "coat_stand", "whiteboard", "door_frame", "stool", "bench"]
    )
    if kind == "table":
        return furniture.table(centre, yaw, width=float(rng.uniform(0.8, 1.8)), depth=float(rng.uniform(0.6, 1.0)))
    if kind == "desk":
        return furniture.desk(centre, yaw)
    if kind == "chair":
        return furniture.chair(centre, yaw)
    if kind == "office_chair":
        return furniture.chair(centre, yaw, style="office", armrests=bool(rng.random() < 0.5))
    if kind == "stool":
        return furniture.chair(centre, yaw, style="stool")
    if kind == "sofa":
        return furniture.sofa(centre, yaw)
    if kind == "shelf":
        return furniture.shelf(centre, yaw)
    if kind == "cupboard":
        return furniture.cupboard(centre, yaw)
    if kind == "boxes":
        return furniture.boxes(centre, yaw, rng, n=int(rng.integers(1, 5)))
    if kind == "bin":
        return furniture.bin_(centre)
    if kind == "plant":
        return furniture.plant(centre, rng, height=float(rng.uniform(0.6, 1.8)))
    if kind == "pillar":
        return furniture.pillar(centre, round_=bool(rng.random() < 0.5))
    if kind == "coat_stand":
        return furniture.coat_stand(centre, yaw, coat=bool(rng.random() < 0.6))
    if kind == "whiteboard":
        return furniture.whiteboard(centre, yaw)
    if kind == "bench":
        return furniture.bench(centre, yaw)
    return furniture.door_frame(centre, yaw)


def _camera(rng: np.random.Generator, config: TrainingConfig, w: float, d: float) -> tuple[np.ndarray, float, tuple]:
    # near the west wall looking into the room; often close to a side wall too, so that walls
    # are also seen at grazing angles (where the Kinect's depth steps cut them into strips)
    x = float(rng.uniform(0.3, 0.8))
    if rng.random() < 0.4:
        y = float(rng.choice([rng.uniform(0.4, 1.2), rng.uniform(d - 1.2, d - 0.4)]))
    else:
        y = float(rng.uniform(0.35 * d, 0.65 * d))
    yaw = float(rng.uniform(-0.6, 0.6))
    h = float(rng.uniform(*config.camera_height))
    tilt = math.radians(float(rng.uniform(*config.camera_tilt_deg)))
    return robot_camera_pose(x, y, yaw, height=h, tilt=tilt), yaw, (x, y)


def _free(xy: np.ndarray, taken: list[tuple[np.ndarray, np.ndarray]], margin: float, lo: np.ndarray, hi: np.ndarray) -> bool:
    a_lo, a_hi = lo - margin, hi + margin
    return all(np.any(a_hi < t_lo) or np.any(a_lo > t_hi) for t_lo, t_hi in taken)


#: Camera placements: height range (m), downward pitch range (deg), largest roll (deg).
PLACEMENTS: dict[str, tuple[tuple[float, float], tuple[float, float], float]] = {
    "robot": ((0.6, 1.5), (0.0, 15.0), 2.0),
    "tripod": ((1.2, 1.9), (0.0, 25.0), 4.0),
    "elevated": ((2.0, 3.5), (15.0, 45.0), 15.0),
}

#: Depth sensors of the placement study: the Kinect v1 model, and an Asus Xtion (OpenNI's 570.3 px focal length).
SENSORS: dict[str, DepthCameraConfig] = {
    "kinect_v1": KINECT_V1,
    "xtion": dataclasses.replace(KINECT_V1, intrinsics=CameraIntrinsics(fx=570.3, fy=570.3)),
}
#: Every depth camera training and evaluation frames can be rendered with (:data:`SENSORS`, the Kinect v2, time of
#: flight, 512x424, 70.6 x 60 deg, and the Kinect v1 at 320x240, as OpenNI's QVGA mode streams it).
CAMERAS: dict[str, DepthCameraConfig] = {
    **SENSORS, "kinect_v2": KINECT_V2,
    "kinect_v1_qvga": dataclasses.replace(KINECT_V1, intrinsics=CameraIntrinsics(width=320, height=240, fx=262.5, fy=262.5,
                                                                                  cx=159.5, cy=119.5)),
}


class _CameraDraw:
    """The camera of each training frame: the Kinect v1, or with ``sensors`` one of it and them at random."""

    def __init__(self, sensors: tuple[str, ...], seed: int) -> None:
        self.names = ["kinect_v1", *sensors]
        self.cameras = {n: DepthCamera(CAMERAS[n]) for n in self.names}
        self.rng = np.random.default_rng([seed, 13])

    def __call__(self) -> DepthCamera:
        if len(self.names) == 1:  # (no draw: the frames of the default training set do not change)
            return self.cameras["kinect_v1"]
        return self.cameras[self.names[int(self.rng.integers(len(self.names)))]]


def placement_pose(rng: np.random.Generator, placement: str, position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Camera -> floor pose of a ``placement`` (:data:`PLACEMENTS`) at floor point ``position`` looking towards ``target``.

    Height, pitch and roll are drawn from the placement's ranges (roll either way).
    """
    if placement not in PLACEMENTS:
        raise InputError(f"placement must be one of {tuple(PLACEMENTS)}, got {placement!r}")
    (h0, h1), (p0, p1), roll_max = PLACEMENTS[placement]
    d = np.asarray(target, dtype=np.float64)[:2] - np.asarray(position, dtype=np.float64)[:2]
    yaw = math.atan2(d[1], d[0]) + float(rng.normal(0, 0.1))
    pose = robot_camera_pose(float(position[0]), float(position[1]), yaw, height=float(rng.uniform(h0, h1)),
                             tilt=math.radians(float(rng.uniform(p0, p1))))
    roll = math.radians(float(rng.uniform(-roll_max, roll_max)))
    c, s_ = math.cos(roll), math.sin(roll)
    pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])  # about the optical axis
    return pose


def add_desk_clutter(scene: Scene, rng: np.random.Generator, probability: float = 0.7) -> int:
    """PC towers (on the desk or beside it) and monitors on the desks and lab benches of ``scene``; returns how many.

    Each desk (class DESK) and bench (a table named ``*/bench``) gets, with ``probability``, a tower on
    its top at one end (or on the floor beside it, one in three) and, on a bench, one or two monitors:
    the person-high clutter of the issue's lab (tops at 1.05-1.3 m).
    """
    added = 0
    for obj in list(scene.objects):
        is_bench = obj.cls == ObjectClass.TABLE and obj.name.endswith("/bench")
        if obj.cls != ObjectClass.DESK and not is_bench:
            continue
        if rng.random() >= probability:
            continue
        v = obj.mesh.vertices
        lo, hi = v.min(axis=0), v.max(axis=0)
        long_axis = int(np.argmax(hi[:2] - lo[:2]))
        yaw = float(rng.choice([0.0, math.pi / 2])) + (math.pi / 2 if long_axis == 0 else 0.0)
        centre = 0.5 * (lo + hi)
        end = centre.copy()
        side = float(rng.choice([-1.0, 1.0]))
        end[long_axis] = (hi if side > 0 else lo)[long_axis] - side * 0.18
        floor = rng.random() < 1 / 3
        if floor:
            end[long_axis] += side * 0.35
        base = np.array([end[0], end[1], 0.0 if floor else hi[2]])
        for o in furniture.pc_tower(base, yaw, height=float(rng.uniform(0.36, 0.48)), name=f"{obj.name}/tower"):
            scene.add(o)
        added += 1
        if is_bench:
            for k in range(int(rng.integers(1, 3))):
                spot = centre.copy()
                spot[long_axis] += (k - 0.5) * 0.6 * side
                mon_yaw = yaw + float(rng.choice([0.0, math.pi]))
                for o in furniture.monitor(np.array([spot[0], spot[1], hi[2]]), mon_yaw, name=f"{obj.name}/monitor{k}"):
                    scene.add(o)
                added += 1
    return added


def torso_clutter(rng: np.random.Generator, xy: np.ndarray) -> list:
    """One static thing of a person's size and build at floor ``xy``: a coat stand with a coat, a tall plant,
    a PC tower on a cabinet, or a round pillar (the false positives of a fixed camera)."""
    kind = str(rng.choice(["coat_stand", "plant", "tower_stack", "pillar"]))
    yaw = float(rng.uniform(-math.pi, math.pi))
    if kind == "coat_stand":
        return furniture.coat_stand(xy, yaw, coat=True, hat=bool(rng.random() < 0.3))
    if kind == "plant":
        return furniture.plant(xy, rng, height=float(rng.uniform(1.3, 1.9)))
    if kind == "pillar":
        return furniture.pillar(xy, size=float(rng.uniform(0.3, 0.5)), round_=True)
    cab_h = float(rng.uniform(0.6, 0.8))
    objs = furniture.cupboard(xy, yaw, width=0.5, depth=0.45, height=cab_h)
    objs += furniture.pc_tower(np.array([xy[0], xy[1], cab_h]), yaw, height=float(rng.uniform(0.36, 0.48)))
    return objs


def free_spot(rng: np.random.Generator, scene: Scene, clearance: float) -> np.ndarray | None:
    """A floor point inside ``scene``'s bounds with ``clearance`` m around a 0.5 m square free of furniture (None: none found)."""
    rects = free_floor_obstacles(scene)
    lo, hi = scene.bounds_min[:2] + clearance, scene.bounds_max[:2] - clearance
    if np.any(hi <= lo):
        return None
    for _ in range(50):
        xy = rng.uniform(lo, hi)
        if not footprint_overlaps(xy - 0.25, xy + 0.25, rects, clearance):
            return xy
    return None


def placement_training_frames(n: int, rng: np.random.Generator, sensors: tuple[str, ...] = ()
                              ) -> Iterator[tuple[str, RGBDFrame]]:
    """Offices and labs with desks, monitors and PC towers seen from the camera placements, with their kind.

    Frame ``k`` uses placement ``k mod 3`` (:data:`PLACEMENTS`: robot, tripod, elevated) in a room corner
    looking at the room's centre, a Kinect v1 or an Xtion (:data:`SENSORS`; and ``sensors`` of :data:`CAMERAS`). Even
    frames are people-free
    (kind "negative") with :func:`add_desk_clutter` and up to 3 :func:`torso_clutter` things; odd ones hold
    1-4 standing, walking or sitting people among the desk clutter (kind "mixed": clusters labelled by purity).
    """
    cameras = {k: DepthCamera(dataclasses.replace(CAMERAS[k], colors=False)) for k in dict.fromkeys([*SENSORS, *sensors])}
    names = list(PLACEMENTS)
    k = 0
    while k < n:
        people = k % 2 == 1
        kind = str(rng.choice(["office", "laboratory"]))
        if people:
            poses = [str(rng.choice(["standing", "walking", "walking", "sitting"])) for _ in range(int(rng.integers(1, 5)))]
            try:
                scene = make_scene(kind, rng, poses=poses, ceiling=False)
            except InputError:  # no seat for a sitter
                scene = make_scene(kind, rng, poses=["walking" if p == "sitting" else p for p in poses], ceiling=False)
        else:
            scene = make_scene(f"{kind}_empty", rng, ceiling=False)
        add_desk_clutter(scene, rng)
        if not people:
            for _ in range(int(rng.integers(0, 4))):
                xy = free_spot(rng, scene, 0.3)
                if xy is not None:
                    for o in torso_clutter(rng, xy):
                        scene.add(o)
        lo, hi = np.asarray(scene.bounds_min), np.asarray(scene.bounds_max)
        target = np.mean([p.position[:2] for p in scene.people], axis=0) if scene.people else 0.5 * (lo + hi)[:2]
        corners = [np.array([x, y]) for x in (lo[0] + 0.3, hi[0] - 0.3) for y in (lo[1] + 0.3, hi[1] - 0.3)]
        pose = placement_pose(rng, names[k % len(names)], corners[int(rng.integers(len(corners)))], target)
        camera = cameras[str(rng.choice(list(cameras)))]
        frame = camera.render(scene, pose, rng, visibility=False)
        if np.count_nonzero(np.isfinite(frame.points[..., 2])) < 5000:
            continue  # looking into a wall from a corner, all nearer than the minimum range: draw again
        k += 1
        yield ("mixed" if people else "negative"), frame


def saw_something(frame: RGBDFrame, min_points: int = 10, min_share: float = 0.0) -> bool:
    """Whether a simulated frame has at least ``min_points`` finite points, and at least ``min_share`` of its pixels.

    A camera drawn against a wall closer than its minimum range sees nothing; such a frame has
    no cluster to learn from and the detector refuses it, so training and the studies skip it.
    A camera drawn inside a shelf may see a sliver through its front: the evaluation asks for a share.
    """
    finite = int(np.count_nonzero(np.isfinite(frame.points[..., 2])))
    return finite >= min_points and finite >= min_share * frame.points[..., 2].size


def simulate_frames(config: TrainingConfig = TrainingConfig()) -> Iterator[tuple[str, RGBDFrame]]:
    """The training frames, each with its kind: "negative", "positive" or "mixed".

    First ``n_room_negative_frames`` of people-free :func:`lsn.sim.rooms.make_scene` rooms,
    ``n_mixed_frames`` of such rooms with people and ``n_placement_frames`` of
    :func:`placement_training_frames` (their own random stream, seeded by ``seed``), then ``n_negative_frames`` people-free
    furnished rooms and ``n_positive_frames`` people-only rooms.

    Yields
    ------
    kind : str
    frame : RGBDFrame
        The simulated Kinect v1 frame (organised (480, 640, 3) points, per-pixel ``person_id``,
        camera -> floor ``pose``, the scene's ``people``), without visible fractions.
    """
    rng = np.random.default_rng(config.seed)
    camera = _CameraDraw(config.sensors, config.seed)
    yield from _room_frames(config, rng, camera, config.n_room_negative_frames, people=False)
    yield from _room_frames(config, rng, camera, config.n_mixed_frames, people=True)
    if config.n_placement_frames:  # its own generator: the frames before and after do not change with it
        yield from placement_training_frames(config.n_placement_frames, np.random.default_rng([config.seed, 12]),
                                             config.sensors)
    for k in range(config.n_negative_frames + config.n_positive_frames):
        negative = k < config.n_negative_frames
        w, d = float(rng.uniform(4.5, 8.0)), float(rng.uniform(4.0, 8.0))
        scene = walled_room(w, d)
        pose, yaw, cam_xy = _camera(rng, config, w, d)
        taken: list[tuple[np.ndarray, np.ndarray]] = [(np.array(cam_xy) - 0.5, np.array(cam_xy) + 0.5)]
        if negative:
            n = int(rng.integers(config.n_furniture[0], config.n_furniture[1] + 1))
            for _ in range(n):
                for _try in range(15):
                    # mostly in front of the camera, so that the furniture is seen
                    r = rng.uniform(0.8, 5.0)
                    b = yaw + rng.uniform(-0.55, 0.55)
                    c = (cam_xy[0] + r * math.cos(b), cam_xy[1] + r * math.sin(b))
                    if not (0.3 < c[0] < w - 0.3 and 0.3 < c[1] < d - 0.3):
                        continue
                    item_yaw = float(rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2]) + rng.normal(0, 0.2))
                    objs = _furniture(rng, c, item_yaw)
                    lo, hi = furniture.footprint(objs)
                    if _free(np.array(c), taken, 0.1, lo, hi):
                        for o in objs:
                            scene.add(o)
                        taken.append((lo, hi))
                        break
        else:
            n = int(rng.integers(1, config.max_people + 1))
            for pid in range(n):
                for _try in range(30):
                    r = rng.uniform(*config.person_distance)
                    b = yaw + rng.uniform(-0.45, 0.45)
                    c = np.array([cam_xy[0] + r * math.cos(b), cam_xy[1] + r * math.sin(b)])
                    if not (0.5 < c[0] < w - 0.5 and 0.5 < c[1] < d - 0.5):
                        continue
                    if not _free(c, taken, 0.15, c - 0.35, c + 0.35):
                        continue
                    pose_name = str(rng.choice(config.poses))
                    facing = float(rng.uniform(-math.pi, math.pi))
                    objs: list = []
                    kwargs: dict = {}
                    if pose_name == "sitting":
                        style = str(rng.choice(["four_legs", "office", "stool"]))
                        chair_centre = c
                        objs += furniture.chair(chair_centre, facing, style=style)
                        seat = furniture.chair_seat(chair_centre, facing, style=style)
                        c, facing, kwargs = seat.position, seat.yaw, {"seat_height": seat.height}
                    body = sample_body(rng)
                    person_objs, truth = make_person(
                        pid, body, pose_name, c, facing, phase=float(rng.random()), rng=rng, **kwargs
                    )
                    objs += person_objs
                    scene.add_person(objs, truth)
                    taken.append((truth.box_min[:2], truth.box_max[:2]))
                    break
        yield ("negative" if negative else "positive"), camera().render(scene, pose, rng, visibility=False)


_ROOM_KINDS = ("office", "laboratory", "corridor", "living_room", "entrance")


def _room_frames(config: TrainingConfig, rng: np.random.Generator, camera: _CameraDraw, n: int, *,
                 people: bool) -> Iterator[tuple[str, RGBDFrame]]:
    """Frames of :func:`lsn.sim.rooms.make_scene` rooms seen from a robot pose inside them, with their kind."""
    for _ in range(n):
        kind = str(rng.choice(_ROOM_KINDS))
        scene = make_scene(kind if people else f"{kind}_empty", rng, ceiling=False)
        lo, hi = np.asarray(scene.bounds_min), np.asarray(scene.bounds_max)
        # a camera near a random wall, looking across the room (a robot's view)
        side = int(rng.integers(4))
        u = float(rng.uniform(0.2, 0.8))
        x = [lo[0] + 0.4, hi[0] - 0.4, lo[0] + u * (hi[0] - lo[0]), lo[0] + u * (hi[0] - lo[0])][side]
        y = [lo[1] + u * (hi[1] - lo[1]), lo[1] + u * (hi[1] - lo[1]), lo[1] + 0.4, hi[1] - 0.4][side]
        yaw = [0.0, math.pi, math.pi / 2, -math.pi / 2][side] + float(rng.uniform(-0.6, 0.6))
        pose = robot_camera_pose(x, y, yaw, height=float(rng.uniform(*config.camera_height)),
                                 tilt=math.radians(float(rng.uniform(*config.camera_tilt_deg))))
        yield ("mixed" if people else "negative"), camera().render(scene, pose, rng, visibility=False)


def training_set(
    detector, config: TrainingConfig = TrainingConfig(), *, progress: bool = False, return_kinds: bool = False
) -> tuple:
    """Cluster features and labels of the simulated frames for ``detector`` (a SurfaceNormalDetector).

    Returns
    -------
    x : ndarray of shape (n_samples, n_features)
    y : ndarray of shape (n_samples,) in {0, 1}
    counts : dict
        Frames and samples of each kind.
    kinds : ndarray of shape (n_samples,) str
        Only with ``return_kinds``: "negative", "positive" or "mixed", the frame kind of each sample.
    """
    xs, ys, kinds = [], [], []
    counts = {"negative_frames": 0, "positive_frames": 0, "mixed_frames": 0, "positives": 0,
              "negatives_from_empty_rooms": 0, "negatives_from_people_frames": 0, "ambiguous_skipped": 0}
    frames = simulate_frames(config)
    if progress:
        from tqdm import tqdm

        frames = tqdm(frames, total=config.n_frames, desc="simulating")
    for kind, fr in frames:
        if not saw_something(fr):
            counts["empty_frames_skipped"] = counts.get("empty_frames_skipped", 0) + 1  # the camera saw nothing
            continue
        seg = detector.segment(fr.points, fr.pose)
        y = detector.cluster_labels(seg, fr.person_id)
        counts[f"{kind}_frames"] += 1
        if np.ndim(fr.points) == 3:  # the coarsest pixels the model learns from (the detector warns beyond them)
            stride = detector.config.input.pixel_stride
            step = pixel_step_deg(np.asarray(fr.points)[::stride, ::stride])
            if step is not None:
                counts["pixel_deg_max"] = max(counts.get("pixel_deg_max", 0.0), round(step, 4))
        counts["ambiguous_skipped"] += int((y < 0).sum())
        if kind == "negative":
            y = np.where(y >= 0, 0, -1)  # nobody there: every clear cluster is a negative
            counts["negatives_from_empty_rooms"] += int((y == 0).sum())
        else:
            counts["positives"] += int((y == 1).sum())
            counts["negatives_from_people_frames"] += int((y == 0).sum())
        use = y >= 0
        xs.append(seg.features[use])
        ys.append(y[use])
        kinds.append(np.full(int(use.sum()), kind))
    if return_kinds:
        return np.concatenate(xs), np.concatenate(ys), counts, np.concatenate(kinds)
    return np.concatenate(xs), np.concatenate(ys), counts
