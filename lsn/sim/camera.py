"""Depth cameras: the Kinect v1 (structured light) and Kinect v2 (time of flight) models.

The camera ray casts one ray per pixel through the pinhole model and turns the
exact depth into a measurement with the effects of the real sensors:

* axial noise whose standard deviation grows with the square of the depth,
  ``sigma_z = c0 + c1 z + c2 z^2`` (the total error, quantisation included).
  :data:`KINECT_V1` uses ``0.0005 + 0.0009 z^2`` m (1.4 mm at 1 m, 8.6 mm at
  3 m, 23 mm at 5 m), fitted to the plane residuals of the shared real Kinect
  clouds (``results/sim_realism``); :data:`KINECT_V1_LITERATURE` uses the model
  of Nguyen, Izadi & Lovell (2012), ``0.0012 + 0.0019 (z - 0.4)^2`` m (1.9 mm at
  1 m, 41 mm at 5 m), in line with Khoshelham & Elberink (2012), who report a
  random error growing quadratically to about 4 cm at 5 m;
* disparity quantisation: the Kinect v1 measures disparity in steps of 1/8 px
  with a 7.5 cm baseline and an IR focal length of 580 px, so depth comes in
  steps of ``z^2 / (8 * 0.075 * 580)``: 11.5 mm at 2 m, 46 mm at 4 m, 72 mm at
  5 m (the steps of the shared real cloud office1.pcd are 11.5, 26, 46.5 and
  72 mm at 2, 3, 4 and 5 m); then the OpenNI driver's whole millimetres;
* the projector shadow: with the pattern projector ``projector_baseline`` along
  +x of the IR camera (negative: along -x), background just beside a foreground
  edge receives no pattern and returns nothing (computed exactly along the
  epipolar rows). Off in :data:`KINECT_V1`: the shared real clouds, registered to
  the colour camera, show no consistent shadow side;
* missing returns at depth edges (a pixel whose 3x3 neighbourhood jumps by more
  than ``edge_jump`` of its depth drops out with ``edge_dropout_prob``), and at
  grazing incidence; flying pixels between foreground and background (ToF);
* range limits, a fading of returns between ``falloff_start`` and
  ``range_max``, and the invalid image border of a depth image registered to
  the colour camera.

Output is an organized cloud in the optical frame (x right, y down, z forward),
NaN where nothing was seen, with the ground truth of every pixel.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.geometry import CameraIntrinsics
from lsn.sim.frames import MultiDepthFrame, RGBDFrame
from lsn.sim.raycast import Hits, RangeSensor, RayCaster, as_caster, check_pose, visible_fractions
from lsn.sim.scene import ObjectClass, PersonTruth, Scene, SceneObject

log = logging.getLogger(__name__)

MAX_SIM_PIXELS = 1 << 22
"""Most pixels of a simulated depth image (4.2 M, 2048 x 2048): a (h, w, 3) float64 buffer stays near 100 MB."""


@dataclass(frozen=True)
class DepthCameraConfig:
    """A depth camera: geometry, range limits and the noise model (defaults: Kinect v1)."""

    intrinsics: CameraIntrinsics = field(default_factory=CameraIntrinsics, description="pinhole intrinsics of the depth image")
    range_min: float = field(0.5, description="nearest depth measured (m); nearer surfaces give no return")
    range_max: float = field(8.0, description="farthest depth ever measured (m)")
    falloff_start: float = field(5.5, description="depth (m) beyond which returns fade out linearly, none left at range_max")
    noise_c0: float = field(0.0005, description="axial noise sigma_z = c0 + c1 z + c2 z^2: constant term (m)")
    noise_c1: float = field(0.0, description="axial noise: linear coefficient (1)")
    noise_c2: float = field(0.0009, description="axial noise: quadratic coefficient (1/m)")
    noise_includes_quantisation: bool = field(
        True, description="the noise model is the total error: the Gaussian part is reduced by the quantisation's share"
    )
    depth_resolution: float = field(0.001, description="depth is finally rounded to this step (m; OpenNI: 1 mm); 0 disables")
    disparity_step_px: float = field(0.125, description="disparity quantisation step (px); 0 disables quantisation")
    disparity_baseline: float = field(0.075, description="stereo baseline used for the disparity quantisation (m)")
    disparity_focal: float = field(580.0, description="IR focal length used for the disparity quantisation (px)")
    projector_baseline: float = field(
        0.0, description="offset of the pattern projector along +x (m; Kinect v1 hardware 0.075): shadows left of "
        "foreground edges; negative: along -x, shadows to the right; 0 disables"
    )
    edge_jump: float = field(0.05, description="relative depth jump within 3x3 pixels that marks a depth edge")
    edge_dropout_prob: float = field(0.1, description="probability that a depth-edge pixel returns nothing")
    flying_pixel_prob: float = field(
        0.0, description="probability that a kept depth-edge pixel lies between foreground and background (ToF)"
    )
    grazing_start_deg: float = field(85.0, description="incidence angle (deg) beyond which returns start to drop out")
    grazing_end_deg: float = field(89.5, description="incidence angle (deg) beyond which nothing returns")
    dropout_prob: float = field(0.0, description="probability that any pixel returns nothing")
    invalid_border: tuple[int, int, int, int] = field(
        (8, 32, 17, 9),
        description="image margins (left, right, top, bottom, px) that never return, as a depth image registered "
        "to the colour camera (median of the shared real Kinect clouds)",
    )
    colors: bool = field(True, description="also render a class-coloured, shaded colour image")

    def __post_init__(self) -> None:
        if not isinstance(self.intrinsics, CameraIntrinsics):
            raise InputError(f"DepthCameraConfig.intrinsics must be a CameraIntrinsics, got {type(self.intrinsics).__name__}")
        if self.intrinsics.width * self.intrinsics.height > MAX_SIM_PIXELS:  # every image of a frame is this size
            raise InputError(f"DepthCameraConfig: {self.intrinsics.width} x {self.intrinsics.height} px is more than "
                             f"the simulator's bound of {MAX_SIM_PIXELS:,} pixels")
        if not 0.0 <= self.range_min < self.range_max:
            raise InputError(f"DepthCameraConfig: need 0 <= range_min < range_max, got {self.range_min}, {self.range_max}")
        if not self.range_min <= self.falloff_start <= self.range_max:
            raise InputError(f"DepthCameraConfig: falloff_start {self.falloff_start} outside the range limits")
        if not self.grazing_start_deg <= self.grazing_end_deg:
            raise InputError("DepthCameraConfig: grazing_start_deg must not exceed grazing_end_deg")
        if len(self.invalid_border) != 4 or min(self.invalid_border) < 0:
            raise InputError(f"DepthCameraConfig.invalid_border must be 4 margins >= 0, got {self.invalid_border}")
        if self.depth_resolution < 0.0 or self.disparity_step_px < 0.0:
            raise InputError("DepthCameraConfig: depth_resolution and disparity_step_px must be >= 0")
        for name in ("edge_dropout_prob", "flying_pixel_prob", "dropout_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"DepthCameraConfig.{name} must lie in [0, 1], got {getattr(self, name)}")

    def noise_sigma(self, z: np.ndarray) -> np.ndarray:
        """Total axial noise (m) at depth ``z`` (m)."""
        z = np.asarray(z, dtype=np.float64)
        return np.maximum(self.noise_c0 + self.noise_c1 * z + self.noise_c2 * z * z, 0.0)

    def quantisation_step(self, z: np.ndarray) -> np.ndarray:
        """Depth step (m) of the disparity quantisation at depth ``z`` (0 without quantisation).

        The final rounding to ``depth_resolution`` comes on top.
        """
        z = np.asarray(z, dtype=np.float64)
        if self.disparity_step_px <= 0.0:
            return np.zeros_like(z)
        return z * z * self.disparity_step_px / (self.disparity_baseline * self.disparity_focal)


KINECT_V1 = DepthCameraConfig()
"""Kinect v1 / Asus Xtion (structured light) through OpenNI, 640x480, fx = fy = 525, as measured on the real clouds."""

KINECT_V1_LITERATURE = DepthCameraConfig(noise_c0=0.0015, noise_c1=-0.00152, noise_c2=0.0019)
"""Kinect v1 with the noise model of Nguyen et al. (2012): 1.9 mm at 1 m, 41 mm at 5 m."""

KINECT_V2 = DepthCameraConfig(
    intrinsics=CameraIntrinsics(
        width=512,
        height=424,
        fx=256.0 / math.tan(math.radians(70.6 / 2)),
        fy=212.0 / math.tan(math.radians(60.0 / 2)),
        cx=255.5,
        cy=211.5,
    ),
    range_min=0.5,
    range_max=8.0,
    falloff_start=4.5,
    # Fankhauser et al. 2015 (Kinect v2 for mobile robot navigation): 1.5 - 0.5 z + 0.3 z^2 mm
    noise_c0=0.0015,
    noise_c1=-0.0005,
    noise_c2=0.0003,
    noise_includes_quantisation=False,
    disparity_step_px=0.0,
    depth_resolution=0.0,
    projector_baseline=0.0,
    edge_dropout_prob=0.2,
    flying_pixel_prob=0.3,
    grazing_start_deg=75.0,
    grazing_end_deg=88.0,
    invalid_border=(0, 0, 0, 0),
)
"""Kinect v2 (time of flight), 512x424, 70.6 x 60 deg field of view."""

# colour of each ObjectClass value (index cls + 1: the first entry is "nothing")
_CLASS_COLORS = np.array(
    [
        [0, 0, 0], [150, 150, 150], [205, 195, 175], [230, 230, 230], [160, 110, 60], [190, 140, 80],
        [140, 100, 60], [90, 90, 160], [130, 90, 50], [170, 130, 90], [200, 170, 110], [80, 80, 80],
        [60, 150, 60], [180, 180, 190], [150, 120, 90], [110, 80, 60], [220, 60, 60], [240, 160, 40],
        [230, 80, 180], [120, 120, 120],
    ],
    dtype=np.float32,
)
_PERSON_COLORS = np.array(
    [[228, 26, 28], [55, 126, 184], [77, 175, 74], [152, 78, 163], [255, 127, 0], [166, 86, 40], [247, 129, 191],
     [0, 190, 190], [200, 200, 0], [100, 50, 200]],
    dtype=np.float32,
)
_PALETTE = np.concatenate([_CLASS_COLORS, _PERSON_COLORS])


def camera_pose_looking_at(position: np.ndarray, target: np.ndarray, up: np.ndarray | None = None) -> np.ndarray:
    """Camera (optical frame: x right, y down, z forward) -> world pose looking from ``position`` at ``target``.

    Parameters
    ----------
    position, target : array-like of shape (3,)
        World points (floor frame, z up).
    up : array-like of shape (3,) or None
        World direction that appears up in the image (default +z; +x when looking straight up or down).

    Returns
    -------
    ndarray of shape (4, 4)
    """
    position = np.asarray(position, dtype=np.float64).reshape(3)
    target = np.asarray(target, dtype=np.float64).reshape(3)
    z = target - position
    n = np.linalg.norm(z)
    if not np.isfinite(n) or n < 1e-9:
        raise InputError("camera_pose_looking_at: position and target must differ and be finite")
    z /= n
    up_v = np.array([0.0, 0.0, 1.0]) if up is None else np.asarray(up, dtype=np.float64).reshape(3)
    x = np.cross(z, up_v)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, np.array([1.0, 0.0, 0.0]) if up is None else np.array([0.0, 1.0, 0.0]))
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    pose = np.eye(4)
    pose[:3, 0], pose[:3, 1], pose[:3, 2], pose[:3, 3] = x, y, z, position
    return pose


def robot_camera_pose(x: float, y: float, yaw: float, height: float = 1.1, tilt: float = 0.0) -> np.ndarray:
    """Camera -> world pose of a camera on a robot at (x, y) facing ``yaw`` (rad).

    ``height`` is the optical centre above the floor (m); ``tilt`` (rad) pitches the
    camera down towards the floor (negative: up). Returns shape (4, 4).
    """
    forward = np.array([math.cos(yaw) * math.cos(tilt), math.sin(yaw) * math.cos(tilt), -math.sin(tilt)])
    position = np.array([x, y, height], dtype=np.float64)
    return camera_pose_looking_at(position, position + forward)


class DepthCamera(RangeSensor):
    """A simulated depth camera.

    Parameters
    ----------
    config : DepthCameraConfig
        Geometry and noise model (default: Kinect v1).
    """

    def __init__(self, config: DepthCameraConfig = KINECT_V1) -> None:
        self.config = config
        self._dirs_cam = config.intrinsics.ray_directions().reshape(-1, 3)
        self._inv_len = (1.0 / np.linalg.norm(self._dirs_cam, axis=1)).astype(np.float32)
        intr = config.intrinsics
        left, right, top, bottom = config.invalid_border
        inside = np.zeros((intr.height, intr.width), dtype=bool)
        inside[top : intr.height - bottom, left : intr.width - right] = True
        self._inside = inside.ravel()
        self._pose_key: bytes | None = None
        self._pose_cache: dict[bytes, np.ndarray] = {}
        self._u_cam = np.ascontiguousarray(self._dirs_cam[:, 0], dtype=np.float32)
        self._v_cam = np.ascontiguousarray(self._dirs_cam[:, 1], dtype=np.float32)
        self._dirs_world = np.zeros((0, 3), np.float32)
        self._rays = np.zeros((0, 6), np.float32)
        # first hits on the static objects, per (pose, static objects): reused while a camera stands still
        self._static_hits: dict[tuple, tuple[list[SceneObject], Hits]] = {}

    def _cache_pose(self, pose: np.ndarray) -> None:
        """Make the world rays of ``pose`` current, keeping those of the last few poses."""
        key = pose.tobytes()
        if key == self._pose_key:
            return
        if key not in self._pose_cache:
            # world direction = R @ (u, v, 1), column by column in float32 (a BLAS (n, 3) x (3, 3)
            # product is far slower); the rays as Open3D takes them, (n, 6) float32
            r = pose[:3, :3].astype(np.float32)
            u, v = self._u_cam, self._v_cam
            rays = np.empty((len(u), 6), dtype=np.float32)
            rays[:, :3] = pose[:3, 3]
            for k in range(3):
                rays[:, 3 + k] = u * r[k, 0] + v * r[k, 1] + r[k, 2]
            if len(self._pose_cache) >= 8:
                self._pose_cache.pop(next(iter(self._pose_cache)))
            self._pose_cache[key] = rays
        self._rays = self._pose_cache[key]
        self._dirs_world = self._rays[:, 3:]
        self._pose_key = key

    # -- RangeSensor -----------------------------------------------------------------
    def sight_rays(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera centre (3,) and the world direction of every pixel's ray with unit depth, (h*w, 3) float32."""
        pose = check_pose(pose)
        self._cache_pose(pose)
        return pose[:3, 3].copy(), self._dirs_world

    def in_range(self, t: np.ndarray) -> np.ndarray:
        """Depths inside [range_min, range_max]."""
        return (t >= self.config.range_min) & (t <= self.config.range_max)

    def _roi_rect(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray) -> tuple[int, int, int, int] | None:
        """Image rectangle (v0, v1, u0, u1), inclusive, that the box projects to; None when it is empty."""
        intr = self.config.intrinsics
        pose = check_pose(pose)
        corners = np.array(np.meshgrid(*zip(box_min, box_max), indexing="ij")).reshape(3, -1).T
        cam = (corners - pose[:3, 3]) @ pose[:3, :3]
        if np.all(cam[:, 2] <= 1e-3):  # all behind the camera
            return None
        if np.any(cam[:, 2] <= 1e-3):  # around the camera: any pixel may see it
            return 0, intr.height - 1, 0, intr.width - 1
        u = intr.fx * cam[:, 0] / cam[:, 2] + intr.cx
        v = intr.fy * cam[:, 1] / cam[:, 2] + intr.cy
        u0 = max(int(math.floor(u.min())) - 1, 0)
        u1 = min(int(math.ceil(u.max())) + 1, intr.width - 1)
        v0 = max(int(math.floor(v.min())) - 1, 0)
        v1 = min(int(math.ceil(v.max())) + 1, intr.height - 1)
        if u0 > u1 or v0 > v1:
            return None
        return v0, v1, u0, u1

    def roi(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray) -> np.ndarray:
        """Pixels (flat indices) inside the image rectangle that the box projects to."""
        rect = self._roi_rect(pose, box_min, box_max)
        if rect is None:
            return np.zeros(0, dtype=np.int64)
        v0, v1, u0, u1 = rect
        vv, uu = np.mgrid[v0 : v1 + 1, u0 : u1 + 1]
        return (vv * self.config.intrinsics.width + uu).ravel()

    def select_in_roi(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray,
                      mask: np.ndarray) -> np.ndarray:
        """Flat indices of the pixels in the box's image rectangle where ``mask`` (h*w,) is True."""
        intr = self.config.intrinsics
        rect = self._roi_rect(pose, box_min, box_max)
        if rect is None:
            return np.zeros(0, dtype=np.int64)
        v0, v1, u0, u1 = rect
        rr, cc = np.nonzero(mask.reshape(intr.height, intr.width)[v0 : v1 + 1, u0 : u1 + 1])
        return (rr + v0) * intr.width + (cc + u0)

    def far_bound(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray) -> float:
        """Largest depth of the box's corners (the ray parameter is the depth)."""
        pose = check_pose(pose)
        corners = np.array(np.meshgrid(*zip(box_min, box_max), indexing="ij")).reshape(3, -1).T
        return float(np.max((corners - pose[:3, 3]) @ pose[:3, 2]))

    def in_view_fraction(self, pose: np.ndarray, box_min: np.ndarray, box_max: np.ndarray, *, n: int = 8) -> float:
        """Fraction of the box ``box_min``..``box_max`` (world) inside the field of view and depth range.

        Measured on an ``n`` x ``n`` x ``3n`` grid of points filling the box (z the long axis, as
        for a person): those in front of the camera whose pixel lies in the image and whose depth
        is within ``range_min``..``range_max``. 0.0 for a box behind the camera.
        """
        intr = self.config.intrinsics
        pose = check_pose(pose)
        axes = [np.linspace(lo, hi, k) for lo, hi, k in zip(np.asarray(box_min, float), np.asarray(box_max, float), (n, n, 3 * n))]
        pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
        cam = (pts - pose[:3, 3]) @ pose[:3, :3]
        z = cam[:, 2]
        front = z > 1e-6
        u = np.where(front, intr.fx * cam[:, 0] / np.where(front, z, 1.0) + intr.cx, -1.0)
        v = np.where(front, intr.fy * cam[:, 1] / np.where(front, z, 1.0) + intr.cy, -1.0)
        inside = front & (u >= -0.5) & (u <= intr.width - 0.5) & (v >= -0.5) & (v <= intr.height - 0.5) & self.in_range(z)
        return float(np.mean(inside))

    def in_sight_fraction(self, frame: RGBDFrame, person: PersonTruth) -> float:
        """Fraction of ``person``'s body this camera sees in ``frame``.

        The share inside the field of view and depth range (:meth:`in_view_fraction` of the
        body's box) times the unhidden share of that part (``frame.visible_fraction``, which
        counts only the lines of sight inside the image).
        """
        return frame.visible_fraction.get(person.person_id, 0.0) * self.in_view_fraction(frame.pose, person.box_min, person.box_max)

    # -- rendering -------------------------------------------------------------------
    def render(
        self,
        scene: Scene | RayCaster,
        pose: np.ndarray,
        rng: np.random.Generator,
        *,
        stamp: float = 0.0,
        visibility: bool = True,
        reuse_static: bool = True,
    ) -> RGBDFrame:
        """Render one frame.

        Parameters
        ----------
        scene : Scene or RayCaster
            The world; pass a :class:`RayCaster` to share one BVH between sensors.
        pose : ndarray of shape (4, 4)
            Camera (optical frame) -> world.
        rng : numpy.random.Generator
            Source of all noise.
        stamp : float
            Time of the frame (s).
        visibility : bool
            Compute ``visible_fraction`` (one extra small cast per person).
        reuse_static : bool
            When the camera renders from a pose it rendered before, reuse its first hits on
            the static objects (everything but people and what they carry) if those are the
            same objects, and cast only the rays that can meet the people. The frame is the
            same as without reuse.

        Returns
        -------
        RGBDFrame
        """
        cfg = self.config
        intr = cfg.intrinsics
        h, w = intr.height, intr.width
        n = h * w
        pose = check_pose(pose)
        caster = as_caster(scene)
        people = list(caster.scene.people) if caster.scene is not None else []
        key = pose.tobytes()
        pose_seen = key == self._pose_key or key in self._pose_cache
        self._cache_pose(pose)
        hits = self._first_hits(caster, pose, reuse_static and pose_seen)
        z = hits.t  # float32; directions have unit depth: t is the depth
        geom = self.in_range(z)

        vis = visible_fractions(caster, self, pose, hits.person_id, hits.cls, z) if visibility else {}

        # probability of a return per pixel, a product over independent causes
        keep_p = np.ones(n, dtype=np.float32)
        if cfg.falloff_start < cfg.range_max:
            far = np.flatnonzero(z > cfg.falloff_start)
            keep_p[far] = np.clip((cfg.range_max - z[far]) / (cfg.range_max - cfg.falloff_start), 0.0, 1.0)
        cos_inc = self._cos_incidence(hits)
        if cfg.grazing_start_deg < 90.0:
            steep = np.flatnonzero(cos_inc < math.cos(math.radians(cfg.grazing_start_deg)))
            inc = np.degrees(np.arccos(np.minimum(cos_inc[steep], 1.0)))
            span = max(cfg.grazing_end_deg - cfg.grazing_start_deg, 1e-9)
            keep_p[steep] *= np.clip((cfg.grazing_end_deg - inc) / span, 0.0, 1.0)
        if cfg.dropout_prob > 0.0:
            keep_p *= 1.0 - cfg.dropout_prob
        z_img = np.minimum(z, np.float32(1e3)).reshape(h, w)  # no hit: far away
        zmax = _filter3(z_img, np.maximum)
        zmin = _filter3(z_img, np.minimum)
        edge = ((zmax - zmin) > cfg.edge_jump * z_img).ravel() & geom
        if cfg.edge_dropout_prob > 0.0:
            keep_p[edge] *= 1.0 - cfg.edge_dropout_prob
        keep = geom & (rng.random(n, dtype=np.float32) < keep_p) & self._inside
        if cfg.projector_baseline != 0.0:
            keep &= ~self._projector_shadow(z_img).ravel()

        # axial noise, then disparity quantisation (float32: depth to better than 1 um)
        ik = np.flatnonzero(keep)
        zk = z[ik]
        sigma = (np.float32(cfg.noise_c2) * zk + np.float32(cfg.noise_c1)) * zk + np.float32(cfg.noise_c0)
        np.maximum(sigma, 0.0, out=sigma)
        bf_step = np.float32(cfg.disparity_baseline * cfg.disparity_focal / max(cfg.disparity_step_px, 1e-12))
        if cfg.noise_includes_quantisation and (cfg.disparity_step_px > 0.0 or cfg.depth_resolution > 0.0):
            # uniform rounding to a step q adds q^2 / 12 of variance: take it off the Gaussian part
            sigma *= sigma
            if cfg.disparity_step_px > 0.0:
                step = zk * zk / bf_step
                sigma -= step * step / np.float32(12.0)
            sigma -= np.float32(cfg.depth_resolution**2 / 12.0)
            np.maximum(sigma, 0.0, out=sigma)
            np.sqrt(sigma, out=sigma)
        zn = rng.standard_normal(len(ik), dtype=np.float32)
        zn *= sigma
        zn += zk
        if cfg.disparity_step_px > 0.0:
            q = np.rint(bf_step / np.maximum(zn, np.float32(1e-3)))  # disparity in steps
            zn = bf_step / np.maximum(q, np.float32(1.0))
        if cfg.depth_resolution > 0.0:
            res = np.float32(cfg.depth_resolution)
            zn = np.rint(zn / res) * res
        ok = (zn >= cfg.range_min) & (zn <= cfg.range_max)  # noise may push a depth past the limits
        ik, zn = ik[ok], zn[ok]
        depth = np.full(n, np.nan)
        depth[ik] = zn  # to float64

        person_id = np.full(n, -1, dtype=np.int32)
        object_class = np.full(n, -1, dtype=np.int32)
        person_id[ik] = hits.person_id[ik]
        object_class[ik] = hits.cls[ik]
        mixed = np.zeros(n, dtype=bool)
        if cfg.flying_pixel_prob > 0.0:
            cand = ik[edge[ik]]
            fly = cand[rng.random(len(cand)) < cfg.flying_pixel_prob]
            lo = zmin.ravel()[fly].astype(np.float64)
            hi = np.minimum(zmax.ravel()[fly], cfg.range_max).astype(np.float64)
            depth[fly] = np.maximum(lo + rng.random(len(fly)) * np.maximum(hi - lo, 0.0), cfg.range_min)
            person_id[fly] = -1
            object_class[fly] = -1
            mixed[fly] = True

        points = self._dirs_cam * depth[:, None]
        colors = self._colors(cos_inc, object_class, person_id).reshape(h, w, 3) if cfg.colors else None
        return RGBDFrame(
            points=points.reshape(h, w, 3),
            person_id=person_id.reshape(h, w),
            object_class=object_class.reshape(h, w),
            pose=pose.copy(),
            intrinsics=intr,
            people=people,
            visible_fraction=vis,
            stamp=float(stamp),
            colors=colors,
            mixed=mixed.reshape(h, w),
        )

    def _first_hits(self, caster: RayCaster, pose: np.ndarray, reuse_static: bool) -> Hits:
        """First hits of every pixel's ray at ``pose``, the current one (see ``render``'s ``reuse_static``)."""
        if not reuse_static:
            return caster.cast_packed(self._rays, float64=False)
        objs = caster.objects
        is_static = [o.person_id < 0 and o.cls != ObjectClass.CARRIED for o in objs]
        static = [o for o, st in zip(objs, is_static) if st]
        key = (self._pose_key, tuple(id(o) for o in static))
        if key not in self._static_hits:  # (the objects are held, so their ids stay theirs)
            if len(self._static_hits) >= 4:
                self._static_hits.pop(next(iter(self._static_hits)))
            self._static_hits[key] = (static, RayCaster(static, nthreads=caster.nthreads).cast_packed(
                self._rays, float64=False))
        base = self._static_hits[key][1]
        static_index = np.array([-1] + [i for i, st in enumerate(is_static) if st], dtype=np.int64)
        obj = static_index[base.geometry]  # into caster.objects, -1 for no hit
        t, cls, pid, nrm = base.t, base.cls, base.person_id, base.normals
        moving = [i for i, st in enumerate(is_static) if not st]
        if moving:
            intr = self.config.intrinsics
            mask = np.zeros((intr.height, intr.width), dtype=bool)
            for i in moving:
                rect = self._roi_rect(pose, objs[i].mesh.vertices.min(axis=0), objs[i].mesh.vertices.max(axis=0))
                if rect is not None:
                    mask[rect[0] : rect[1] + 1, rect[2] : rect[3] + 1] = True
            ids = np.flatnonzero(mask)
            dyn = RayCaster([objs[i] for i in moving], nthreads=caster.nthreads).cast_packed(
                self._rays[ids], float64=False)
            near = dyn.t < t[ids]
            sel = ids[near]
            t, cls, pid, nrm, obj = t.copy(), cls.copy(), pid.copy(), nrm.copy(), obj.copy()
            t[sel], cls[sel], pid[sel], nrm[sel] = dyn.t[near], dyn.cls[near], dyn.person_id[near], dyn.normals[near]
            obj[sel] = np.array([-1, *moving], dtype=np.int64)[dyn.geometry[near]]
        return Hits(t=t, geometry=(obj + 1).astype(np.uint32), cls=cls, person_id=pid, normals=nrm,
                    _gid_to_obj=np.arange(-1, len(objs), dtype=np.int64))

    def _cos_incidence(self, hits: Hits) -> np.ndarray:
        """|cos| of the angle between each pixel's ray and the normal it hit, float32 (h*w,)."""
        nr = hits.normals
        d = self._dirs_world
        c = nr[:, 0] * d[:, 0]
        c += nr[:, 1] * d[:, 1]
        c += nr[:, 2] * d[:, 2]
        np.abs(c, out=c)
        c *= self._inv_len
        return c

    def _projector_shadow(self, z_img: np.ndarray) -> np.ndarray:
        """Pixels the pattern projector (at +x; -x for a negative baseline) cannot reach, shape (h, w), bool.

        ``z_img`` is the exact depth, (h, w) float32, a large value (1e3) where nothing was hit.
        Along each row the projector column of a pixel is ``u - f b / z``; a pixel is in shadow
        when a pixel to its right maps to a projector column left of its own (pixels without a
        hit map to their own column and shadow nothing).
        """
        cfg = self.config
        if cfg.projector_baseline < 0.0:  # the mirror image: projector at -x
            return self._shadow_of(z_img[:, ::-1], -cfg.projector_baseline)[:, ::-1]
        return self._shadow_of(z_img, cfg.projector_baseline)

    def _shadow_of(self, z_img: np.ndarray, baseline: float) -> np.ndarray:
        h, w = z_img.shape
        fb = np.float32(self.config.intrinsics.fx * baseline)
        up = np.arange(w, dtype=np.float32)[None, :] - fb / z_img
        # running minimum of the projector column over the pixels strictly to the right
        right_min = np.empty_like(up)
        right_min[:, -1] = np.inf
        right_min[:, :-1] = np.minimum.accumulate(up[:, :0:-1], axis=1)[:, ::-1]
        return up > right_min + np.float32(0.5)

    def _colors(self, cos_inc: np.ndarray, object_class: np.ndarray, person_id: np.ndarray) -> np.ndarray:
        idx = np.clip(object_class + 1, 0, len(_CLASS_COLORS) - 1)
        is_p = person_id >= 0
        idx[is_p] = len(_CLASS_COLORS) + person_id[is_p] % len(_PERSON_COLORS)
        shade = (0.35 + 0.65 * cos_inc)[:, None]
        return (np.take(_PALETTE, idx, axis=0) * shade).astype(np.uint8)


def _filter3(img: np.ndarray, op: np.ufunc) -> np.ndarray:
    """3x3 maximum (``op=np.maximum``) or minimum filter with edge padding, shape as ``img``."""
    p = np.pad(img, 1, mode="edge")
    r = op(op(p[:, :-2], p[:, 1:-1]), p[:, 2:])
    return op(op(r[:-2], r[1:-1]), r[2:])


def room_corner_poses(scene: Scene, n: int = 4, *, height: float | None = None, inset: float = 0.15,
                      target_height: float = 0.8) -> list[np.ndarray]:
    """Poses of ``n`` (1-4) wall sensors in the upper corners of the scene's bounds, looking at its centre.

    Parameters
    ----------
    scene : Scene
        Its ``bounds_min``/``bounds_max`` give the room.
    n : int
        Number of sensors (corners taken in the order (min, min), (max, max), (min, max), (max, min)).
    height : float or None
        Mounting height (m); default 0.1 m below the top of the bounds.
    inset : float
        Distance from the walls (m).
    target_height : float
        Height of the point the sensors look at, above the room centre (m).

    Returns
    -------
    list of ndarray of shape (4, 4)
    """
    if not 1 <= n <= 4:
        raise InputError(f"room_corner_poses: n must be 1..4, got {n}")
    lo = np.asarray(scene.bounds_min, dtype=np.float64) + inset
    hi = np.asarray(scene.bounds_max, dtype=np.float64) - inset
    z = (hi[2] - 0.1 + inset) if height is None else float(height)
    centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, target_height])
    corners = [(lo[0], lo[1]), (hi[0], hi[1]), (lo[0], hi[1]), (hi[0], lo[1])]
    return [camera_pose_looking_at(np.array([cx, cy, z]), centre) for cx, cy in corners[:n]]


class DepthSensorRig:
    """Several fixed depth sensors of one model (default Kinect v2), e.g. on the walls of a room.

    Parameters
    ----------
    poses : list of ndarray of shape (4, 4)
        Sensor (optical frame) -> world pose of each sensor.
    config : DepthCameraConfig
    """

    def __init__(self, poses: list[np.ndarray], config: DepthCameraConfig = KINECT_V2) -> None:
        if not poses:
            raise InputError("DepthSensorRig: give at least one sensor pose")
        self.poses = [check_pose(p).copy() for p in poses]
        self.config = config
        self.camera = DepthCamera(config)

    def render(self, scene: Scene | RayCaster, rng: np.random.Generator, *, stamp: float = 0.0,
               visibility: bool = True) -> MultiDepthFrame:
        """Render every sensor at one scene instant (one BVH build); ``frames[i]`` is the view from ``poses[i]``."""
        caster = as_caster(scene)
        frames = [self.camera.render(caster, p, rng, stamp=stamp, visibility=visibility) for p in self.poses]
        people = list(caster.scene.people) if caster.scene is not None else []
        return MultiDepthFrame(frames=frames, people=people, stamp=float(stamp))


def render_multi(
    scene: Scene | RayCaster,
    poses: list[np.ndarray],
    rng: np.random.Generator,
    *,
    config: DepthCameraConfig = KINECT_V2,
    stamp: float = 0.0,
    visibility: bool = True,
) -> MultiDepthFrame:
    """Render several fixed depth sensors (default Kinect v2) looking at one scene instant.

    A one-off :class:`DepthSensorRig`; keep a rig to render a sequence (it caches the rays).
    """
    return DepthSensorRig(poses, config).render(scene, rng, stamp=stamp, visibility=visibility)


__all__ = [
    "KINECT_V1",
    "KINECT_V1_LITERATURE",
    "KINECT_V2",
    "DepthCamera",
    "DepthCameraConfig",
    "DepthSensorRig",
    "camera_pose_looking_at",
    "render_multi",
    "robot_camera_pose",
    "room_corner_poses",
]
