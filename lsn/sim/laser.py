"""2D laser scanners: SICK LMS200 by default, any ``sensor_msgs/LaserScan`` geometry on request.

Each beam is cast as ``n_sub_rays`` rays spread over the beam's divergence.
With ``range_model="centre"`` the range is the centre ray's; when the sub-rays
straddle an edge (one departs by more than ``mixed_gap`` from the plane the
centre ray hit), the beam returns, with probability ``mixed_prob``, a *mixed*
range anywhere between the foreground and the background (the veiling effect
of real scanners). With ``range_model="footprint"`` the range is the mean of
the sub-rays that hit, and the beam returns when at least ``min_hit_fraction``
of them hit: a beam half on a leg still returns, at a range pulled towards what
else it covers (this widens and flattens leg clusters as in the real bags).
With ``range_model="nearest"`` a beam reports the nearest surface that covers at least
``min_hit_fraction`` of its sub-rays (else the next one), at the mean range of the
sub-rays on it: a beam a third on a leg reports the leg (legs widen, as in the real
bags) and a leg's edge beams make no phantom points half-way to the wall behind; with
probability ``mixed_prob`` (only when its surfaces lie within ``mixed_max_gap`` of
each other) a beam that also covers another surface returns their mean range weighted
by return energy (1 / t^2), a point a little behind the nearer surface or, for a far
background, between the two (the mixed pixels of real scanners). With the centre and
footprint models a beam whose sub-rays meet different surfaces is *mixed* and carries
no label; with the nearest model only a beam that returned a mixed range is. Then Gaussian noise and the sensor's resolution; beams drop out at
grazing incidence and at random (dark surfaces).

No return: the beam's range is ``no_return_value`` of the config (``inf`` by
default, as ROS drivers of the LMS200 and the shared benchmark bag write; the
leg_tracker bags write 0, see :data:`LEG_TRACKER_SCANNER`). Either way
``LaserScan.valid()`` is False there.
"""

from __future__ import annotations

import dataclasses
import logging
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.scan import LaserScan
from lsn.sim.frames import LaserFrame
from lsn.sim.raycast import RangeSensor, RayCaster, as_caster, check_pose, visible_fractions
from lsn.sim.scene import Scene

log = logging.getLogger(__name__)

MAX_BEAMS = 100_000
"""Most beams of one simulated scan (a real 2D scanner has a few thousand)."""

MAX_SUB_RAYS = 99
"""Most rays cast per beam."""


@dataclass(frozen=True)
class LaserConfig:
    """A 2D laser scanner: beam geometry, limits and noise (defaults: SICK LMS200, 180 deg at 0.5 deg, 8 m)."""

    n_beams: int = field(361, description="number of beams")
    angle_min: float = field(-math.pi / 2, description="angle of the first beam (rad), counter-clockwise from x forward")
    angle_increment: float = field(math.radians(0.5), description="angle between beams (rad)")
    range_min: float = field(0.05, description="nearest range measured (m)")
    range_max: float = field(8.0, description="farthest range measured (m)")
    noise_sigma: float = field(0.015, description="range noise standard deviation (m)")
    noise_sigma_per_m: float = field(0.0, description="extra range noise per metre of range (m/m)")
    range_resolution: float = field(0.001, description="ranges are rounded to this step (m); 0 disables")
    beam_divergence_deg: float = field(0.25, description="full angular width of a beam (deg), spanned by the sub-rays")
    n_sub_rays: int = field(3, description="rays cast per beam across its width, odd (1: no mixed measurements)")
    range_model: Literal["centre", "footprint", "nearest"] = field(
        "centre", description="a beam's range: the centre ray's (mixed between surfaces with mixed_prob), the mean "
        "of the sub-rays that hit (the beam footprint), or the mean over the nearest surface that covers "
        "min_hit_fraction of the footprint (mixed with the rest with mixed_prob)"
    )
    min_hit_fraction: float = field(
        0.3, description="footprint / nearest models: share of the sub-rays that must hit (one surface, for nearest) "
        "for a return")
    mixed_gap: float = field(
        0.05, description="a sub-ray farther than this (m) from the plane the centre ray hit makes the beam an edge beam"
    )
    mixed_prob: float = field(0.5, description="probability that an edge beam returns a range between its surfaces")
    mixed_max_gap: float = field(
        float("inf"), description="nearest model: an edge beam mixes only when its surfaces lie within this depth (m) "
        "of each other (their echoes merge); farther apart, it reports the nearest surface (the first echo)"
    )
    grazing_start_deg: float = field(80.0, description="incidence angle (deg) beyond which beams start to drop out")
    grazing_end_deg: float = field(89.0, description="incidence angle (deg) beyond which nothing returns")
    dropout_prob: float = field(0.002, description="probability that any beam returns nothing (dark surfaces)")
    no_return_value: float = field(float("inf"), description="range written for a beam without return (inf, 0, nan, ...)")
    mount_height: float = field(0.30, description="height of the scan plane above the floor (m) for robot poses")
    frame_id: str = field("laser", description="frame id of the scans")

    def __post_init__(self) -> None:
        if not 1 <= self.n_beams <= MAX_BEAMS:  # every ray of every beam is cast at once
            raise InputError(f"LaserConfig.n_beams must lie in 1..{MAX_BEAMS}, got {self.n_beams}")
        if not 1 <= self.n_sub_rays <= MAX_SUB_RAYS or self.n_sub_rays % 2 == 0:
            raise InputError(f"LaserConfig.n_sub_rays must be odd (a centre ray and pairs around it) and at most "
                             f"{MAX_SUB_RAYS}, got {self.n_sub_rays}")
        if not 0.0 <= self.range_min < self.range_max:
            raise InputError(f"LaserConfig: need 0 <= range_min < range_max, got {self.range_min}, {self.range_max}")
        if not math.isfinite(self.angle_increment) or self.angle_increment == 0.0:
            raise InputError("LaserConfig.angle_increment must be finite and non-zero")
        if self.range_model not in ("centre", "footprint", "nearest"):
            raise InputError(
                f"LaserConfig.range_model must be 'centre', 'footprint' or 'nearest', got {self.range_model!r}")
        if not self.mixed_max_gap > 0:
            raise InputError(f"LaserConfig.mixed_max_gap must be > 0, got {self.mixed_max_gap}")
        for name in ("mixed_prob", "dropout_prob", "min_hit_fraction"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise InputError(f"LaserConfig.{name} must lie in [0, 1], got {getattr(self, name)}")

    @property
    def angles(self) -> np.ndarray:
        """Angle of every beam (rad), shape (n_beams,)."""
        return self.angle_min + self.angle_increment * np.arange(self.n_beams)


SICK_LMS200 = LaserConfig()
"""SICK LMS200: 180 deg at 0.5 deg (361 beams), 8 m, 15 mm noise, 0.30 m above the floor."""

LEG_TRACKER_SCANNER = LaserConfig(
    n_beams=768,
    angle_min=-2.356194496154785,
    angle_increment=0.006135923322290182,
    range_min=0.03,
    range_max=11.0,
    noise_sigma=0.001,
    noise_sigma_per_m=0.0007,
    range_model="nearest",
    beam_divergence_deg=1.0,
    n_sub_rays=9,
    mixed_prob=0.3,
    no_return_value=0.0,
    mount_height=0.25,
)
"""The scanner of the shared leg_tracker bags: 768 beams over 270 deg (0.352 deg), 11 m, no return = 0.

Fitted to those bags: 1 mm + 0.7 mm/m range noise (the beam-to-beam noise of smooth runs,
from second differences of neighbouring ranges in negative_2 and positive_6: 1.2 mm at
0.3-1 m, 1.8 mm at 1-2 m, 3 mm at 2-5 m, 4-5 mm beyond; the old 4 mm made simulated legs
twice as jagged as real ones, mean angular difference 0.67 against 0.36 rad at 1-2 m), a
1 deg footprint that reports the nearest surface covering 30 % of it (legs as wide as real
ones), mixed ranges on 30 % of the edge beams (the old footprint mean put a phantom point
half-way to the background on every edge beam: 9.9 % of the simulated points were isolated
against 1-1.5 % in the real bags), 0.25 m above the floor (``results/sim_realism``).
See ``results/laser_sources/README.md``.
"""

LEG_TRACKER_SCANNER_FOOTPRINT = dataclasses.replace(
    LEG_TRACKER_SCANNER, noise_sigma=0.004, noise_sigma_per_m=0.0005, range_model="footprint", mixed_prob=0.5
)
"""The previous leg_tracker preset (kept for comparisons): 4 mm noise (the temporal spread of static beams) and
the footprint-mean range model, which puts a phantom point between a leg and the wall behind on every edge beam."""

BENCHMARK_SCANNER = LaserConfig(
    n_beams=245,
    angle_min=-0.6013204455375671,
    angle_increment=0.006135923322290182,
    range_min=0.02,
    range_max=5.6,
    noise_sigma=0.01,
    beam_divergence_deg=0.25,
    no_return_value=float("inf"),
    frame_id="base_laser_link",
)
"""The scanner of the shared person-following benchmark bag: 245 beams, -34.5..+51.3 deg, 5.6 m."""

SICK_LMS1XX = LaserConfig(
    n_beams=541,
    angle_min=-math.radians(135.0),
    angle_increment=math.radians(0.5),
    range_min=0.5,
    range_max=20.0,
    noise_sigma=0.012,
    range_model="nearest",
    beam_divergence_deg=0.86,
    n_sub_rays=7,
    mixed_prob=0.4,
    no_return_value=0.0,
    mount_height=0.35,
)
"""SICK LMS1xx (LMS111 / LMS151): 270 deg at 0.5 deg (541 beams), 0.5-20 m, 12 mm statistical error,
15 mrad (0.86 deg) beam divergence; its ROS driver writes 0 for no echo."""

SICK_TIM = LaserConfig(
    n_beams=811,
    angle_min=-math.radians(135.0),
    angle_increment=math.radians(1.0 / 3.0),
    range_min=0.05,
    range_max=25.0,
    noise_sigma=0.02,
    range_model="nearest",
    beam_divergence_deg=0.9,
    n_sub_rays=7,
    mixed_prob=0.4,
    no_return_value=float("inf"),
    mount_height=0.25,
)
"""SICK TiM5xx (TiM571): 270 deg at 1/3 deg (811 beams), 0.05-25 m, 20 mm statistical error; no echo is inf."""

HOKUYO_UTM30LX = LaserConfig(
    n_beams=1081,
    angle_min=-math.radians(135.0),
    angle_increment=math.radians(0.25),
    range_min=0.1,
    range_max=30.0,
    noise_sigma=0.01,
    range_model="nearest",
    beam_divergence_deg=0.4,
    n_sub_rays=5,
    mixed_prob=0.5,
    no_return_value=0.001,
    mount_height=0.30,
)
"""Hokuyo UTM-30LX: 270 deg at 0.25 deg (1,081 beams), 0.1-30 m, +-30 mm below 10 m (10 mm sigma); the
scanner's error codes (1-19 mm, here 1 mm) stand in the ranges for no return, below range_min."""

HOKUYO_URG04LX = LaserConfig(
    n_beams=683,
    angle_min=-math.radians(120.0),
    angle_increment=2 * math.pi / 1024,
    range_min=0.02,
    range_max=5.6,
    noise_sigma=0.004,
    noise_sigma_per_m=0.003,
    range_model="nearest",
    beam_divergence_deg=0.7,
    n_sub_rays=5,
    mixed_prob=0.5,
    no_return_value=float("nan"),
    mount_height=0.20,
)
"""Hokuyo URG-04LX: 240 deg at 0.352 deg (683 beams), 0.02-5.6 m, +-10 mm to 1 m then 1 % of the range;
no return is NaN."""

RPLIDAR_A = LaserConfig(
    n_beams=360,
    angle_min=-math.pi,
    angle_increment=math.radians(1.0),
    range_min=0.15,
    range_max=12.0,
    noise_sigma=0.005,
    noise_sigma_per_m=0.005,
    range_model="nearest",
    beam_divergence_deg=0.6,
    n_sub_rays=3,
    mixed_prob=0.3,
    no_return_value=float("inf"),
    mount_height=0.20,
)
"""Slamtec RPLidar A1/A2-class: 360 deg at 1 deg (360 beams), 0.15-12 m, about 1 % range error; no return is inf."""

SCANNER_PRESETS: dict[str, LaserConfig] = {
    "leg_tracker": LEG_TRACKER_SCANNER,
    "leg_tracker_footprint": LEG_TRACKER_SCANNER_FOOTPRINT,
    "lms200": SICK_LMS200,
    "benchmark": BENCHMARK_SCANNER,
    "sick_lms1xx": SICK_LMS1XX,
    "sick_tim": SICK_TIM,
    "hokuyo_utm30lx": HOKUYO_UTM30LX,
    "hokuyo_urg04lx": HOKUYO_URG04LX,
    "rplidar_a": RPLIDAR_A,
}
"""The named scanner presets (what ``lsn simulate`` and the laser studies accept)."""


def laser_pose(x: float, y: float, yaw: float, height: float = 0.30) -> np.ndarray:
    """Laser (x forward, y left, z up) -> world pose of a level scanner at (x, y, height) facing ``yaw`` (rad)."""
    c, s = math.cos(yaw), math.sin(yaw)
    pose = np.eye(4)
    pose[:2, :2] = [[c, -s], [s, c]]
    pose[:3, 3] = [x, y, height]
    return pose


class Laser2D(RangeSensor):
    """A simulated 2D laser scanner.

    Parameters
    ----------
    config : LaserConfig
        Beam geometry and noise (default: SICK LMS200).
    """

    def __init__(self, config: LaserConfig = SICK_LMS200) -> None:
        self.config = config
        a = config.angles
        self._dirs_laser = np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
        half = math.radians(config.beam_divergence_deg) / 2
        offs = np.linspace(-half, half, config.n_sub_rays) if config.n_sub_rays > 1 else np.zeros(1)
        sub = (a[:, None] + offs[None, :]).ravel()
        self._sub_laser = np.column_stack([np.cos(sub), np.sin(sub), np.zeros_like(sub)])

    def pose_at(self, x: float, y: float, yaw: float) -> np.ndarray:
        """Laser -> world pose at (x, y) facing ``yaw`` at the configured mounting height."""
        return laser_pose(x, y, yaw, self.config.mount_height)

    # -- RangeSensor -----------------------------------------------------------------
    def sight_rays(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Scanner centre (3,) and unit world direction of every beam (n_beams, 3)."""
        pose = check_pose(pose)
        return pose[:3, 3].copy(), self._dirs_laser @ pose[:3, :3].T

    def in_range(self, t: np.ndarray) -> np.ndarray:
        """Ranges inside [range_min, range_max]."""
        return (t >= self.config.range_min) & (t <= self.config.range_max)

    # -- rendering -------------------------------------------------------------------
    def render(
        self,
        scene: Scene | RayCaster,
        pose: np.ndarray,
        rng: np.random.Generator,
        *,
        stamp: float = 0.0,
        visibility: bool = True,
    ) -> LaserFrame:
        """Render one scan.

        Parameters
        ----------
        scene : Scene or RayCaster
        pose : ndarray of shape (4, 4)
            Laser -> world.
        rng : numpy.random.Generator
        stamp : float
        visibility : bool
            Compute ``visible_fraction``.

        Returns
        -------
        LaserFrame
        """
        cfg = self.config
        pose = check_pose(pose)
        caster = as_caster(scene)
        people = list(caster.scene.people) if caster.scene is not None else []
        n, k = cfg.n_beams, cfg.n_sub_rays
        origin = pose[:3, 3]
        sub_dirs = self._sub_laser @ pose[:3, :3].T
        hits = caster.cast(origin, sub_dirs)
        t_sub = hits.t.reshape(n, k)
        c = k // 2  # the centre ray: the line of sight
        centre = np.arange(n) * k + c
        vis = visible_fractions(caster, self, pose, hits.person_id[centre], hits.cls[centre], t_sub[:, c]) \
            if visibility else {}
        hit_sub = self.in_range(t_sub)
        order = np.argsort(np.abs(np.arange(k) - c), kind="stable")
        if cfg.range_model == "nearest":
            # the surface a beam reports: the nearest one that covers min_hit_fraction of its sub-rays, else the next
            need = max(1, math.ceil(cfg.min_hit_fraction * k - 1e-9))
            dirs_k = sub_dirs.reshape(n, k, 3)
            nrm_k = hits.normals.reshape(n, k, 3).astype(np.float64)

            def surface(cand: np.ndarray) -> np.ndarray:
                """The sub-rays of ``cand`` (n, k) on the plane of the nearest one's hit (within mixed_gap)."""
                j0 = np.argmin(np.where(cand, t_sub, np.inf), axis=1)
                rows = np.arange(n)
                n0 = nrm_k[rows, j0]
                with np.errstate(invalid="ignore", divide="ignore"):
                    plane = np.einsum("ij,ij->i", n0, dirs_k[rows, j0]) * t_sub[rows, j0]
                    expect = plane[:, None] / np.einsum("ij,ikj->ik", n0, dirs_k)
                    return cand & ((np.abs(t_sub - expect) <= cfg.mixed_gap)
                                   | (t_sub <= t_sub[rows, j0][:, None] + cfg.mixed_gap))

            group = surface(hit_sub)
            group2 = surface(hit_sub & ~group)
            first = group.sum(axis=1) >= need
            group = np.where(first[:, None], group, group2)
            ref = order[np.argmax(group[:, order], axis=1)]  # the reported surface's sub-ray nearest the centre
        elif cfg.range_model == "footprint":
            # the reference sub-ray: the hitting one nearest the centre
            ref = order[np.argmax(hit_sub[:, order], axis=1)]
        else:
            ref = np.full(n, c)
        ref_flat = np.arange(n) * k + ref
        t = t_sub[np.arange(n), ref]
        pid = hits.person_id[ref_flat]
        cls = hits.cls[ref_flat]

        cos_inc = np.abs(np.einsum("ij,ij->i", hits.normals[ref_flat], sub_dirs[ref_flat]))
        inc = np.degrees(np.arccos(np.clip(cos_inc, 0.0, 1.0)))
        span = max(cfg.grazing_end_deg - cfg.grazing_start_deg, 1e-9)
        keep_p = np.clip((cfg.grazing_end_deg - inc) / span, 0.0, 1.0) * (1.0 - cfg.dropout_prob)
        u_keep = rng.random(n)
        u_mixed = rng.random(n)
        frac = rng.random(n)
        noise = rng.standard_normal(n)

        # an edge beam: a sub-ray's range departs from the plane the reference ray hit
        nrm = hits.normals[ref_flat].astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            depth_n = np.einsum("ij,ij->i", nrm, sub_dirs[ref_flat]) * t  # n . (p_ref - origin)
            expect = depth_n[:, None] / np.einsum("ij,ij->i", np.repeat(nrm, k, axis=0), sub_dirs).reshape(n, k)
            off_plane = np.abs(t_sub - expect) > cfg.mixed_gap
        if cfg.range_model == "nearest":
            n_grp = group.sum(axis=1)
            keep = (n_grp >= need) & (u_keep < keep_p)
            r = np.where(group, t_sub, 0.0).sum(axis=1) / np.maximum(n_grp, 1)
            # a beam whose footprint also covers another surface returns, with mixed_prob, the mean range of all
            # its sub-rays weighted by their return energy (1 / t^2): a point a little behind the nearer surface
            # when the farther one is far or barely covered (the tails at the edges of real leg clusters)
            other = hit_sub & ~group
            t_lo = np.where(hit_sub, t_sub, np.inf).min(axis=1)
            t_hi = np.where(hit_sub, t_sub, -np.inf).max(axis=1)
            mixed = keep & other.any(axis=1) & (t_hi - t_lo <= cfg.mixed_max_gap) & (u_mixed < cfg.mixed_prob)
            with np.errstate(divide="ignore", invalid="ignore"):
                w = np.where(hit_sub, 1.0 / np.maximum(t_sub, cfg.range_min, where=hit_sub, out=np.ones_like(t_sub)) ** 2,
                             0.0)
                r_mix = (w * np.where(hit_sub, t_sub, 0.0)).sum(axis=1) / w.sum(axis=1)
            r[mixed] = r_mix[mixed]
        elif cfg.range_model == "footprint":
            n_hit = hit_sub.sum(axis=1)
            keep = (n_hit >= math.ceil(cfg.min_hit_fraction * k - 1e-9)) & (u_keep < keep_p)
            r = np.where(hit_sub, t_sub, 0.0).sum(axis=1) / np.maximum(n_hit, 1)
            other_object = (hits.geometry.reshape(n, k) != hits.geometry[ref_flat][:, None]) & hit_sub
            mixed = keep & ((off_plane & hit_sub) | other_object).any(axis=1)
        else:
            keep = self.in_range(t) & (u_keep < keep_p)
            r = t.copy()
            finite = np.isfinite(t_sub)
            edge = keep & (off_plane | ~finite).any(axis=1)
            t_lo = np.where(finite, t_sub, np.inf).min(axis=1)
            t_hi = np.where(finite, t_sub, -np.inf).max(axis=1)
            mixed = edge & finite.all(axis=1) & ((t_hi - t_lo) > cfg.mixed_gap) & (u_mixed < cfg.mixed_prob)
            r[mixed] = t_lo[mixed] + frac[mixed] * (t_hi[mixed] - t_lo[mixed])
        r = np.where(keep, r + (cfg.noise_sigma + cfg.noise_sigma_per_m * np.where(keep, r, 0.0)) * noise, np.inf)
        if cfg.range_resolution > 0.0:
            r = np.round(r / cfg.range_resolution) * cfg.range_resolution
        keep &= self.in_range(r)
        mixed &= keep
        ranges = np.where(keep, r, cfg.no_return_value)
        person_id = np.where(keep & ~mixed, pid, -1).astype(np.int32)
        object_class = np.where(keep & ~mixed, cls, -1).astype(np.int32)
        scan = LaserScan(
            ranges=ranges,
            angle_min=cfg.angle_min,
            angle_increment=cfg.angle_increment,
            range_min=cfg.range_min,
            range_max=cfg.range_max,
            stamp=float(stamp),
            frame_id=cfg.frame_id,
        )
        return LaserFrame(
            scan=scan,
            person_id=person_id,
            object_class=object_class,
            pose=pose.copy(),
            people=people,
            visible_fraction=vis,
            stamp=float(stamp),
            mixed=mixed,
        )
