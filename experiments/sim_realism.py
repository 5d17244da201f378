"""How real is the simulator? Simulated laser legs and Kinect frames beside the shared real recordings.

Writes ``results/sim_realism/``: figures (PNG), ``legs.csv``, ``background.csv``,
``kinect.csv``, ``summary.json`` and ``config.json``. Every number comes from a
seeded run: the same command gives the same files.

    python experiments/sim_realism.py            # full run (a few minutes on 2 cores)
    python experiments/sim_realism.py --quick    # a subset, seconds (used by the tests)

Laser: the six positive leg_tracker bags are clustered as leg_tracker does
(Euclidean, 0.13 m, >= 3 points) and the cluster nearest each marked leg position
is measured (points, width |P1 Pn|, depth from the chord) against range. The same
is done on simulated scans of walking people at 0.5-5 m within +-15 deg, with the
simulator's own leg_tracker scanner (``lsn.sim.laser.LEG_TRACKER_SCANNER``, its
defaults: beam footprint, 4 mm noise) at several scanner heights, and with narrower
beam footprints (0.7 and 0.5 deg) at its mount height. Background:
clusters of ``negative_2.bag`` versus simulated empty rooms (``lsn.sim.rooms``,
with their floor clutter) at the preset's mount height.

Kinect v1: the four shared PCL clouds versus simulated desk and office frames
rendered with ``KINECT_V1`` as it is (and, for the noise, the literature model
``KINECT_V1_LITERATURE``): plane-fit depth noise, the depth quantisation steps,
missing returns per tile, invalid borders, and the missing returns at depth edges.
"""

import argparse
import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from lsn.data import data_path
from lsn.io import read_cloud, read_labelled_scans, read_scans
from lsn.scan import LaserScan
from lsn.sim import geometry as g
from lsn.sim import realism as R
from lsn.sim.camera import KINECT_V1, KINECT_V1_LITERATURE, DepthCamera, DepthCameraConfig, camera_pose_looking_at
from lsn.sim.laser import LEG_TRACKER_SCANNER, Laser2D, LaserConfig, laser_pose
from lsn.sim.people import make_person, sample_body
from lsn.sim.raycast import RayCaster
from lsn.sim.rooms import make_scene
from lsn.sim.scene import ObjectClass, Scene, SceneObject
from lsn.studies.experiment import pyplot, results_root, save_figure, write_csv, write_json, write_run_config

log = logging.getLogger("sim_realism")

POSITIVE_BAGS = (1, 2, 3, 4, 6, 7)
RANGE_EDGES = np.round(np.arange(0.0, 5.01, 0.5), 2)
DEPTH_EDGES = np.round(np.arange(0.5, 5.51, 0.25), 2)
LEG_STATS = ("n_points", "width", "depth")
ROOM_KINDS = ("office_empty", "laboratory_empty", "corridor_empty", "living_room_empty", "entrance_empty")
LASER_VARIANTS = {
    # the simulator's LEG_TRACKER_SCANNER as it is, at each height of the sweep
    "leg_tracker": LEG_TRACKER_SCANNER,
    # the same with a narrower beam footprint, at the preset's mount height only: is 1 deg still right?
    "footprint_0.7deg": dataclasses.replace(LEG_TRACKER_SCANNER, beam_divergence_deg=0.7, n_sub_rays=7),
    "footprint_0.5deg": dataclasses.replace(LEG_TRACKER_SCANNER, beam_divergence_deg=0.5, n_sub_rays=5),
}
KINECT_MODELS = {"sim": KINECT_V1, "sim_literature_noise": KINECT_V1_LITERATURE}


@dataclass(frozen=True)
class Settings:
    quick: bool
    seed: int = 7
    n_people: int = 360
    heights: tuple[float, ...] = (0.18, 0.25, 0.30, 0.40)
    beam_variants: tuple[str, ...] = ("footprint_0.7deg", "footprint_0.5deg")
    background_height: float = LEG_TRACKER_SCANNER.mount_height
    bags: tuple[int, ...] = POSITIVE_BAGS
    negative_topics: tuple[str, ...] = ("/left_scan", "/right_scan", "/rear_scan")
    negative_every: int = 2
    n_rooms: int = 10
    scans_per_room: int = 20
    pcds: tuple[str, ...] = ("frame_20121214T142255.814212.pcd", "frame_20121214T142256.068683.pcd",
                             "frame_20121214T142256.332395.pcd", "office1.pcd")
    n_desk_frames: int = 3
    n_office_frames: int = 3
    kinect_models: tuple[str, ...] = field(default=tuple(KINECT_MODELS))

    @staticmethod
    def make(quick: bool, seed: int) -> "Settings":
        if not quick:
            return Settings(quick=False, seed=seed)
        return Settings(quick=True, seed=seed, n_people=80, heights=(0.25,), bags=(4,),
                        negative_topics=("/left_scan",), negative_every=20, n_rooms=2, scans_per_room=4,
                        pcds=("frame_20121214T142255.814212.pcd",), n_desk_frames=1, n_office_frames=0,
                        kinect_models=("sim",), beam_variants=())


# ----------------------------------------------------------------------------- laser: legs


def load_positive(settings: Settings) -> list[list[tuple[LaserScan, np.ndarray]]]:
    """The (scan, marked leg positions) pairs of each positive bag."""
    return [read_labelled_scans(data_path("laser", "leg_tracker", f"positive_{k}_extracted.bag")) for k in settings.bags]


def real_legs(bags: list[list[tuple[LaserScan, np.ndarray]]]) -> tuple[R.ClusterShapes, dict[str, float]]:
    """Shapes of the marked leg clusters of the positive bags, and matching statistics."""
    shapes, dists, n_scans = [], [], 0
    for pairs in bags:
        for scan, positions in pairs:
            sh, md = R.leg_clusters(scan, positions)
            shapes.append(sh)
            dists.append(md)
            n_scans += 1
    md = np.concatenate(dists)
    info = {"scans": n_scans, "legs_marked": int(len(md)), "legs_matched": int(np.sum(md <= 0.05)),
            "match_distance_median_m": float(np.median(md))}
    return R.ClusterShapes.concatenate(shapes), info


def static_beam_noise(bags: list[list[tuple[LaserScan, np.ndarray]]]) -> dict[str, list[float]]:
    """Range noise of the real scanner: std over time of beams that see static background, per metre of range."""
    ranges, stds = [], []
    for pairs in bags:
        scans = [s for s, _ in pairs]
        r = np.stack([s.ranges for s in scans])
        v = np.stack([s.valid() for s in scans])
        r = np.where(v, r, np.nan)
        ok_cols = v.mean(axis=0) > 0.9
        med = np.full(r.shape[1], np.nan)
        med[ok_cols] = np.nanmedian(r[:, ok_cols], axis=0)
        with np.errstate(invalid="ignore"):
            near = np.abs(r - med) < 0.1
        static = ok_cols & (near.mean(axis=0) > 0.95)
        for j in np.flatnonzero(static):
            x = r[near[:, j], j]
            ranges.append(med[j])
            stds.append(float(np.std(x)))
    b = R.binned_summary(np.array(ranges), np.array(stds), np.arange(0.0, 9.01, 1.0))
    return {"bin_lo": b.edges[:-1].tolist(), "count": b.count.tolist(), "median_std_m": b.median.tolist(),
            "q25": b.q25.tolist(), "q75": b.q75.tolist()}


def sim_legs(settings: Settings) -> dict[tuple[str, float], R.ClusterShapes]:
    """Arc clusters (+-15 deg, < 5 m) of simulated walking people, per (variant, scanner height)."""
    rng = np.random.default_rng(settings.seed)
    runs = [("leg_tracker", h) for h in settings.heights]
    runs += [(v, LEG_TRACKER_SCANNER.mount_height) for v in settings.beam_variants]
    lasers = {v: Laser2D(LASER_VARIANTS[v]) for v, _ in runs}
    out: dict[tuple[str, float], list[R.ClusterShapes]] = {key: [] for key in runs}
    for _ in range(settings.n_people):
        dist = rng.uniform(0.5, 5.0)
        bearing = math.radians(rng.uniform(-15.0, 15.0))
        body = sample_body(rng)
        objs, truth = make_person(0, body, "walking", (dist * math.cos(bearing), dist * math.sin(bearing)),
                                  rng.uniform(-math.pi, math.pi), phase=rng.random(), rng=rng)
        scene = Scene("legs", objs, [truth])
        for v, h in runs:
            pose = laser_pose(0.0, 0.0, 0.0, h)
            out[(v, h)].append(R.arc_clusters(lasers[v].render(scene, pose, rng, visibility=False).scan))
    return {key: R.ClusterShapes.concatenate(v) for key, v in out.items()}


def leg_rows(source: str, variant: str, height: float | None, shapes: R.ClusterShapes) -> list[dict]:
    rows = []
    for stat in LEG_STATS:
        b = R.binned_summary(shapes.range, getattr(shapes, stat), RANGE_EDGES)
        for i in range(len(b.count)):
            rows.append({"source": source, "variant": variant, "height_m": height if height is not None else "",
                         "stat": stat, "range_lo": float(b.edges[i]), "range_hi": float(b.edges[i + 1]),
                         "count": int(b.count[i]), "median": b.median[i], "q25": b.q25[i], "q75": b.q75[i]})
    return rows


def mismatch(real: R.ClusterShapes, sim: R.ClusterShapes, stat: str) -> float:
    """Mean over the 0.5-5 m bins of |median_sim - median_real| / IQR_real."""
    br = R.binned_summary(real.range, getattr(real, stat), RANGE_EDGES)
    bs = R.binned_summary(sim.range, getattr(sim, stat), RANGE_EDGES)
    iqr = np.maximum(br.q75 - br.q25, 1e-9)
    d = np.abs(bs.median - br.median) / iqr
    return float(np.nanmean(d[1:]))


# ----------------------------------------------------------------------------- laser: background


def real_background(settings: Settings) -> tuple[R.ClusterShapes, int]:
    """All clusters of the scans of negative_2.bag (every ``negative_every``-th), and the number of scans."""
    bag = data_path("laser", "leg_tracker", "negative_2.bag")
    parts = []
    for topic in settings.negative_topics:
        for scan in read_scans(bag, topic)[:: settings.negative_every]:
            parts.append(R.cluster_shapes(R.scan_clusters(scan)))
    return R.ClusterShapes.concatenate(parts), len(parts)


def sim_background(settings: Settings, height: float, cfg: LaserConfig) -> tuple[R.ClusterShapes, int]:
    """All clusters of scans from free floor points of simulated empty rooms, and the number of scans."""
    rng = np.random.default_rng(settings.seed + 1)
    laser = Laser2D(cfg)
    parts, n_scans = [], 0
    for i in range(settings.n_rooms):
        scene = make_scene(ROOM_KINDS[i % len(ROOM_KINDS)], rng)
        caster = RayCaster(scene)
        obstacles = RayCaster([o for o in scene.objects if o.cls not in (ObjectClass.FLOOR, ObjectClass.CEILING)])
        lo, hi = scene.bounds_min, scene.bounds_max
        done = tries = 0
        while done < settings.scans_per_room and tries < 20 * settings.scans_per_room:
            tries += 1
            x, y = rng.uniform(lo[0] + 0.4, hi[0] - 0.4), rng.uniform(lo[1] + 0.4, hi[1] - 0.4)
            if obstacles.distance(np.array([[x, y, z] for z in (height, 0.5, 1.0)])).min() < 0.4:
                continue
            scan = laser.render(caster, laser_pose(x, y, rng.uniform(-math.pi, math.pi), height), rng,
                                visibility=False).scan
            parts.append(R.cluster_shapes(R.scan_clusters(scan)))
            done += 1
        n_scans += done
    return R.ClusterShapes.concatenate(parts), n_scans


# ----------------------------------------------------------------------------- Kinect


def desk_scene(rng: np.random.Generator) -> tuple[Scene, np.ndarray]:
    """A desk seen from above and in front (as the PCL desk frames): table top, a laptop, a box, a wall."""
    objs: list[SceneObject] = []
    th = rng.uniform(0.72, 0.76)
    objs.append(SceneObject("floor", ObjectClass.FLOOR, g.box((-2.0, -3.0, -0.05), (4.0, 3.0, 0.0))))
    objs.append(SceneObject("wall", ObjectClass.WALL, g.box((1.55, -3.0, 0.0), (1.67, 3.0, 2.6))))
    objs.append(SceneObject("desk", ObjectClass.DESK, g.box((0.3, -0.8, th - 0.03), (1.5, 0.8, th))))
    for sx in (0.35, 1.4):
        for sy in (-0.75, 0.7):
            objs.append(SceneObject("desk/leg", ObjectClass.DESK, g.box((sx, sy, 0.0), (sx + 0.05, sy + 0.05, th - 0.03))))
    bx, by = rng.uniform(0.75, 0.9), rng.uniform(-0.25, -0.1)
    objs.append(SceneObject("laptop", ObjectClass.OTHER, g.box((bx, by, th), (bx + 0.25, by + 0.35, th + 0.03))))
    cx, cy = rng.uniform(0.75, 0.9), rng.uniform(0.15, 0.3)
    objs.append(SceneObject("box", ObjectClass.BOX, g.box((cx, cy, th), (cx + 0.2, cy + 0.25, th + 0.12))))
    cam = np.array([0.0, rng.uniform(-0.05, 0.05), th + rng.uniform(0.55, 0.65)])
    pose = camera_pose_looking_at(cam, np.array([1.05, 0.0, th]))
    return Scene("desk", objs), pose


def office_view(rng: np.random.Generator) -> tuple[Scene, np.ndarray]:
    """An empty simulated office seen from near one wall at robot height, across the room."""
    scene = make_scene("office_empty", rng, size=(float(rng.uniform(5.0, 6.0)), float(rng.uniform(4.0, 5.0))))
    lo, hi = scene.bounds_min, scene.bounds_max
    caster = RayCaster(scene)
    probe = DepthCamera(KINECT_V1)
    for _ in range(50):  # a view across the room, not into a shelf or a chair beside the camera
        cam = np.array([lo[0] + 0.3, rng.uniform(lo[1] + 1.0, hi[1] - 1.0), 1.0])
        target = np.array([hi[0], (lo[1] + hi[1]) / 2 + rng.uniform(-0.5, 0.5), 0.9])
        pose = camera_pose_looking_at(cam, target)
        origin, dirs = probe.sight_rays(pose)
        t = caster.cast(origin, dirs.reshape(-1, 3)[::97]).t
        if np.mean(np.isfinite(t) & (t < 0.8)) < 0.02:
            break
    return scene, pose


@dataclass
class KinectStats:
    noise_z: list[np.ndarray]
    noise_s: list[np.ndarray]
    step_z: list[np.ndarray]
    step_s: list[np.ndarray]
    tile_z: list[np.ndarray]
    tile_nan: list[np.ndarray]
    frames: list[dict]
    gaps: list[R.EdgeGaps]

    @staticmethod
    def empty() -> "KinectStats":
        return KinectStats([], [], [], [], [], [], [], [])

    def add(self, name: str, points: np.ndarray) -> None:
        z, s = R.plane_patch_noise(points, 8)
        self.noise_z.append(z)
        self.noise_s.append(s)
        a, b = R.depth_level_steps(points[..., 2])
        self.step_z.append(a)
        self.step_s.append(b)
        tz, tn = R.nan_fraction_vs_depth(points, 16)
        self.tile_z.append(tz)
        self.tile_nan.append(tn)
        rows_gap = R.edge_gaps(points, axis=1)
        cols_gap = R.edge_gaps(points, axis=0)
        self.gaps.append(rows_gap)
        valid = np.isfinite(points[..., 2])
        self.frames.append({"frame": name, "valid_points": int(valid.sum()), "nan_fraction": float(1 - valid.mean()),
                            **{f"border_{k}_px": v for k, v in R.border_margins(points).items()},
                            "row_edges": rows_gap.n_edges, "row_edges_bridged_fraction": rows_gap.bridged_fraction,
                            "row_bridged_near_right_fraction": _frac(rows_gap.n_bridged_near_right, rows_gap.n_near_right),
                            "row_bridged_near_left_fraction": _frac(rows_gap.n_bridged - rows_gap.n_bridged_near_right,
                                                                    rows_gap.n_edges - rows_gap.n_near_right),
                            "col_edges": cols_gap.n_edges, "col_edges_bridged_fraction": cols_gap.bridged_fraction})

    def cat(self, name: str) -> np.ndarray:
        return np.concatenate(getattr(self, name)) if getattr(self, name) else np.zeros(0)


def _frac(a: int, b: int) -> float:
    return a / b if b else float("nan")


def real_kinect(settings: Settings) -> KinectStats:
    st = KinectStats.empty()
    for name in settings.pcds:
        st.add(name, read_cloud(data_path("rgbd", "pcl", name), organized=True).points)
    return st


def sim_kinect(settings: Settings, name: str, cfg: DepthCameraConfig, *, seed_offset: int = 2) -> KinectStats:
    """Statistics of simulated desk and office frames rendered with ``cfg`` (the same scenes for every model)."""
    rng = np.random.default_rng(settings.seed + seed_offset)
    cam = DepthCamera(dataclasses.replace(cfg, colors=False))
    st = KinectStats.empty()
    for i in range(settings.n_desk_frames):
        scene, pose = desk_scene(rng)
        st.add(f"{name}_desk_{i}", cam.render(scene, pose, rng, visibility=False).points)
    for i in range(settings.n_office_frames):
        scene, pose = office_view(rng)
        st.add(f"{name}_office_{i}", cam.render(scene, pose, rng, visibility=False).points)
    return st


def kinect_rows(source: str, st: KinectStats) -> list[dict]:
    rows = []
    for stat, x, y in (("plane_residual_std", st.cat("noise_z"), st.cat("noise_s")),
                       ("depth_step", st.cat("step_z"), st.cat("step_s")),
                       ("tile_nan_fraction", st.cat("tile_z"), st.cat("tile_nan"))):
        b = R.binned_summary(x, y, DEPTH_EDGES)
        for i in range(len(b.count)):
            rows.append({"source": source, "stat": stat, "depth_lo": float(b.edges[i]), "depth_hi": float(b.edges[i + 1]),
                         "count": int(b.count[i]), "median": b.median[i], "q25": b.q25[i], "q75": b.q75[i],
                         "mean": b.mean[i]})
    return rows


def shadow_ratio(st: KinectStats, baseline: float = 0.075, fx: float = 525.0) -> dict[str, float]:
    """Median of gap width / predicted projector-shadow width f b (1/z_near - 1/z_far), per side of the near surface."""
    out = {}
    for side, want in (("near_right", True), ("near_left", False)):
        ratios = []
        for gp in st.gaps:
            sel = gp.near_right == want
            pred = fx * baseline * (1.0 / gp.z_near[sel] - 1.0 / gp.z_far[sel])
            ratios.append(gp.gap_px[sel] / np.maximum(pred, 1e-9))
        r = np.concatenate(ratios) if ratios else np.zeros(0)
        out[f"{side}_gaps"] = int(len(r))
        out[f"{side}_gap_over_shadow_median"] = float(np.median(r)) if len(r) else float("nan")
    return out


# ----------------------------------------------------------------------------- figures


def _band(ax, x, rows_or_b, label, color, style="-", alpha=0.2):
    b = rows_or_b
    ax.plot(x, b.median, style, color=color, label=label, marker="o", ms=3)
    ax.fill_between(x, b.q25, b.q75, color=color, alpha=alpha, lw=0)


def plot_legs(out: Path, real: R.ClusterShapes, sims: dict, best: dict[str, float], heights) -> list[Path]:
    plt = pyplot()

    x = 0.5 * (RANGE_EDGES[1:] + RANGE_EDGES[:-1])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    units = {"n_points": "points per cluster", "width": "width |P1 Pn| (m)", "depth": "depth from chord (m)"}
    for ax, stat in zip(axes, LEG_STATS):
        _band(ax, x, R.binned_summary(real.range, getattr(real, stat), RANGE_EDGES), "real (6 bags)", "k")
        shown = [("leg_tracker", h) for h in heights if h in (best["leg_tracker"], LEG_TRACKER_SCANNER.mount_height)]
        shown += [key for key in sims if key[0] != "leg_tracker"]
        for (v, h), color in zip(shown, ("tab:blue", "tab:orange", "tab:green", "tab:red")):
            sh = sims[(v, h)]
            _band(ax, x, R.binned_summary(sh.range, getattr(sh, stat), RANGE_EDGES),
                  f"sim {v} h={h:.2f} m", color, "--", 0.12)
        ax.set_xlabel("range (m)")
        ax.set_ylabel(units[stat])
        if stat == "n_points":
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Leg clusters against range: median and IQR (real leg_tracker bags vs simulated walking people)")
    p1 = save_figure(fig, out / "legs_vs_range.png", dpi=110)

    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    for ax, stat in zip(axes, LEG_STATS):
        ax.plot(heights, [mismatch(real, sims[("leg_tracker", h)], stat) for h in heights], "o-", color="tab:blue",
                label="LEG_TRACKER_SCANNER (1 deg footprint)")
        for (v, h), color in zip([k for k in sims if k[0] != "leg_tracker"], ("tab:orange", "tab:green")):
            ax.plot([h], [mismatch(real, sims[(v, h)], stat)], "s", color=color, label=v)
        ax.set_xlabel("scanner height (m)")
        ax.set_ylabel(f"{stat}: mean |sim - real| / IQR_real")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle("Which scanner height matches? Mismatch of the per-range medians (0.5-5 m), lower is better")
    p2 = save_figure(fig, out / "legs_height_sweep.png", dpi=110)
    return [p1, p2]


def plot_background(out: Path, real: R.ClusterShapes, sim: R.ClusterShapes) -> Path:
    plt = pyplot()

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    wb = np.linspace(0, 2.0, 41)
    if len(real) == 0 or len(sim) == 0:
        raise ValueError("background comparison needs clusters on both sides")
    axes[0].hist(np.clip(real.width, 0, 2.0), wb, density=True, histtype="step", color="k", label="real negative_2.bag")
    axes[0].hist(np.clip(sim.width, 0, 2.0), wb, density=True, histtype="step", color="tab:blue", label="sim empty rooms")
    axes[0].set_xlabel("cluster width |P1 Pn| (m, clipped at 2)")
    nb = np.arange(3, 80, 2)
    axes[1].hist(np.clip(real.n_points, 0, 79), nb, density=True, histtype="step", color="k", label="real")
    axes[1].hist(np.clip(sim.n_points, 0, 79), nb, density=True, histtype="step", color="tab:blue", label="sim")
    axes[1].set_xlabel("points per cluster (clipped at 79)")
    for ax in axes:
        ax.set_ylabel("density")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
    fig.suptitle("Background clusters (0.13 m Euclidean, >= 3 points): real empty rooms vs simulated empty rooms")
    p = save_figure(fig, out / "background_clusters.png", dpi=110)
    return p


def plot_kinect(out: Path, real: KinectStats, sims: dict[str, KinectStats], cfg: DepthCameraConfig) -> list[Path]:
    plt = pyplot()

    x = 0.5 * (DEPTH_EDGES[1:] + DEPTH_EDGES[:-1])
    colors = {"sim": "tab:blue", "sim_literature_noise": "tab:red"}
    paths = []
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.3))
    ax = axes[0]
    _band(ax, x, R.binned_summary(real.cat("noise_z"), real.cat("noise_s"), DEPTH_EDGES), "real PCL clouds", "k")
    for name, st in sims.items():
        _band(ax, x, R.binned_summary(st.cat("noise_z"), st.cat("noise_s"), DEPTH_EDGES), name, colors[name], "--", 0.12)
    zz = np.linspace(0.5, 5.5, 100)
    ax.plot(zz, cfg.noise_sigma(zz), ":", color="gray", label="KINECT_V1 sigma_z (total)")
    ax.set_yscale("log")
    ax.set_xlabel("depth (m)")
    ax.set_ylabel("8x8 plane-fit residual std (m)")
    ax.legend(fontsize=7)
    ax.set_title("depth noise")
    ax = axes[1]
    _band(ax, x, R.binned_summary(real.cat("step_z"), real.cat("step_s"), DEPTH_EDGES), "real", "k")
    for name, st in sims.items():
        _band(ax, x, R.binned_summary(st.cat("step_z"), st.cat("step_s"), DEPTH_EDGES), name, colors[name], "--", 0.12)
    ax.plot(zz, cfg.quantisation_step(zz), ":", color="gray", label="z^2 / (8 b f)")
    ax.set_xlabel("depth (m)")
    ax.set_ylabel("gap between distinct depth values (m)")
    ax.legend(fontsize=7)
    ax.set_title("disparity quantisation")
    ax = axes[2]
    for name, st, color, style in [("real", real, "k", "-"), *((n, s, colors[n], "--") for n, s in sims.items())]:
        b = R.binned_summary(st.cat("tile_z"), st.cat("tile_nan"), DEPTH_EDGES)
        ax.plot(x, b.mean, style, marker="o", ms=3, color=color, label=name)
    ax.set_xlabel("median depth of the 16x16 tile (m)")
    ax.set_ylabel("mean fraction of missing pixels per tile")
    ax.legend(fontsize=7)
    ax.set_title("missing returns (tiles with >= 10 % valid)")
    for a in axes:
        a.grid(alpha=0.3)
    p = save_figure(fig, out / "kinect_noise_quantisation_density.png", dpi=110)
    paths.append(p)

    fig, axes = plt.subplots(1, 1 + len(sims), figsize=(5 * (1 + len(sims)), 4), squeeze=False)
    for ax, (name, st) in zip(axes[0], [("real", real), *sims.items()]):
        for side, color in ((True, "tab:green"), (False, "tab:purple")):
            for k, gp in enumerate(st.gaps):
                sel = gp.near_right == side
                pred = 525.0 * 0.075 * (1 / gp.z_near[sel] - 1 / gp.z_far[sel])
                ax.plot(pred, gp.gap_px[sel], ".", ms=3, alpha=0.5, color=color,
                        label=("near side right of gap" if side else "near side left of gap") if k == 0 else None)
        ax.plot([0, 40], [0, 40], "k:", lw=1, label="gap = shadow width")
        ax.set_xlim(0, 40)
        ax.set_ylim(0, 42)
        ax.set_xlabel("predicted projector shadow f b (1/z_near - 1/z_far) (px)")
        ax.set_ylabel("missing pixels across the edge (px)")
        ax.set_title(name)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.suptitle("Missing returns at row depth edges: which side of a foreground edge the gap lies on")
    p = save_figure(fig, out / "kinect_edge_gaps.png", dpi=110)
    paths.append(p)
    return paths


# ----------------------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="sim_realism", description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a small subset (seconds), for the tests")
    parser.add_argument("--out", type=Path, default=None, help="results folder (default results/sim_realism)")
    parser.add_argument("--seed", type=int, default=7, help="seed of every simulated draw")
    args = parser.parse_args(argv)
    settings = Settings.make(args.quick, args.seed)
    out = args.out if args.out is not None else results_root() / "sim_realism"
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    summary: dict = {"quick": settings.quick}

    # 1. laser legs, real then simulated at several heights and variants
    bags = load_positive(settings)
    real, match = real_legs(bags)
    summary["real_legs"] = match
    summary["real_laser_noise"] = static_beam_noise(bags)
    sims = sim_legs(settings)
    rows = leg_rows("real", "leg_tracker_bags", None, real)
    scores: dict[str, dict[str, float]] = {}
    for (variant, h), sh in sims.items():
        rows += leg_rows("sim", variant, h, sh)
        scores[f"{variant}@{h:.2f}"] = {s: mismatch(real, sh, s) for s in LEG_STATS}
        scores[f"{variant}@{h:.2f}"]["mean"] = float(np.mean(list(scores[f"{variant}@{h:.2f}"].values())))
    best = {"leg_tracker": min(settings.heights, key=lambda h: scores[f"leg_tracker@{h:.2f}"]["mean"])}
    summary["leg_mismatch"] = scores
    summary["leg_best_height_m"] = best
    write_csv(out / "legs.csv", rows)

    def width_1_2(sh: R.ClusterShapes) -> float:
        sel = (sh.range >= 1.0) & (sh.range < 2.0)
        return float(np.median(sh.width[sel])) if sel.any() else float("nan")

    summary["leg_width_median_1_2m"] = {"real": width_1_2(real),
                                        **{f"{v}@{h:.2f}": width_1_2(sims[(v, h)]) for v, h in sims}}
    summary["leg_width_median_per_bin_m"] = {
        "range_lo": RANGE_EDGES[:-1].tolist(),
        "real": R.binned_summary(real.range, real.width, RANGE_EDGES).median.tolist(),
        **{f"{v}@{h:.2f}": R.binned_summary(sh.range, sh.width, RANGE_EDGES).median.tolist()
           for (v, h), sh in sims.items()}}

    # 2. background clusters
    real_bg, n_real_scans = real_background(settings)
    sim_bg, n_sim_scans = sim_background(settings, settings.background_height, LEG_TRACKER_SCANNER)
    bg_rows = []
    for source, sh, n in (("real", real_bg, n_real_scans), ("sim", sim_bg, n_sim_scans)):
        row = {"source": source, "scans": n, "clusters": len(sh), "clusters_per_scan": len(sh) / max(n, 1)}
        for stat in ("width", "n_points", "range"):
            v = getattr(sh, stat)
            for q in (10, 25, 50, 75, 90):
                row[f"{stat}_p{q}"] = float(np.percentile(v, q)) if len(v) else float("nan")
        row["fraction_width_lt_0.25m"] = float(np.mean(sh.width < 0.25)) if len(sh) else float("nan")
        bg_rows.append(row)
    write_csv(out / "background.csv", bg_rows)
    summary["background"] = bg_rows

    # 3. Kinect v1
    real_k = real_kinect(settings)
    sim_k = {name: sim_kinect(settings, name, KINECT_MODELS[name]) for name in settings.kinect_models}
    k_rows = kinect_rows("real", real_k)
    for name, st in sim_k.items():
        k_rows += kinect_rows(name, st)
    write_csv(out / "kinect.csv", k_rows)
    write_csv(out / "kinect_frames.csv", real_k.frames + [f for st in sim_k.values() for f in st.frames])
    summary["kinect_shadow"] = {"real": shadow_ratio(real_k), **{n: shadow_ratio(st) for n, st in sim_k.items()}}
    noise = {}
    for name, st in [("real", real_k), *sim_k.items()]:
        b = R.binned_summary(st.cat("noise_z"), st.cat("noise_s"), DEPTH_EDGES)
        noise[name] = {f"{c:.3f}": m for c, m, n in zip(b.centres, b.median, b.count) if n >= 20}
    summary["kinect_plane_residual_median_m"] = noise

    # figures
    figs = plot_legs(out, real, sims, best, settings.heights)
    figs.append(plot_background(out, real_bg, sim_bg))
    figs += plot_kinect(out, real_k, sim_k, KINECT_V1)
    summary["figures"] = [p.name for p in figs]
    summary["seconds"] = round(time.perf_counter() - t0, 1)
    write_json(out / "summary.json", summary)
    write_run_config(out, {"experiment": "sim_realism", "settings": dataclasses.asdict(settings),
                           **{f"laser_{v}": dataclasses.asdict(LASER_VARIANTS[v])
                              for v in ("leg_tracker", *settings.beam_variants)},
                           **{f"kinect_{n}": dataclasses.asdict(KINECT_MODELS[n]) for n in settings.kinect_models},
                           "range_edges_m": RANGE_EDGES.tolist(), "depth_edges_m": DEPTH_EDGES.tolist()})
    log.info("sim_realism written to %s in %.1f s", out, summary["seconds"])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
