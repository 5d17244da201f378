"""Jump-distance segmentation of 2D laser scans into clusters.

Consecutive beams whose points lie closer than a threshold belong to one
cluster; a larger jump, a no-return beam (see :meth:`lsn.scan.LaserScan.valid`;
ranges below ``no_return_below`` too: scanners' error codes) or the end of a scan
starts a new one. Three modes:

* ``"scaled"`` (the default; works for any scanner) -- the threshold is the larger of
  ``jump_distance`` and ``jump_beams`` times the gap between neighbouring beams at that
  range (r * step), and a cluster must span at least ``min_extent`` metres of beams
  ((n - 1) * r * step at its centroid's range) besides ``min_points`` points: the same
  objects become clusters whatever the scanner's angular step (0.25 deg or 1 deg);
* ``"fixed"`` -- one threshold, ``min_points`` alone (the paper's and leg_tracker's rule,
  tuned to a 0.35 deg scanner: :data:`PAPER_SEGMENTATION`);
* ``"adaptive"`` -- the threshold grows with range as the gap between neighbouring beams
  does (the adaptive breakpoint detector of Borges and Aldon, 2004).

Clusters with too few points or wider than a limit (|P1 Pn|) are dropped.

Everything is vectorised over the beams of a whole batch of scans: a batch of
scans with the same beam count is segmented by a few numpy calls.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.scan import LaserScan


@dataclass(frozen=True)
class SegmentationConfig:
    """How a scan is cut into clusters."""

    mode: Literal["scaled", "fixed", "adaptive"] = field(
        "scaled", description="'scaled': jump distance and minimum extent scaled with the angular step and range "
        "(any scanner); 'fixed': one jump-distance threshold; 'adaptive': threshold grows with range (Borges)"
    )
    jump_distance: float = field(
        0.13, description="fixed mode: largest gap (m) between neighbouring points of one cluster; scaled mode: "
        "the smallest such limit"
    )
    jump_beams: float = field(
        3.0, description="scaled mode: the gap limit is at least this many beam spacings (r * step) at the "
        "nearer point's range (a surface seen up to about 70 deg from face-on stays whole)"
    )
    min_extent: float = field(
        0.04, description="scaled mode: clusters whose beams span less (m, (n - 1) * r * step at the centroid) "
        "are dropped (a third of a leg; chair legs and cables seen by a fine scanner go)"
    )
    no_return_below: float = field(
        0.02, description="ranges shorter than this (m) are no returns whatever the scan's range_min (0, and "
        "error codes such as Hokuyo's 1-19 mm)"
    )
    adaptive_lambda_deg: float = field(
        10.0, description="adaptive mode: worst incidence angle (deg) of a surface still seen as one cluster"
    )
    adaptive_noise: float = field(
        0.03, description="adaptive mode: range noise allowance (m, the 3-sigma term) added to the threshold"
    )
    min_points: int = field(3, description="clusters with fewer points are dropped")
    max_width: float = field(1.0, description="clusters whose chord |P1 Pn| is longer (m) are dropped")
    max_range: float = field(float("inf"), description="clusters whose centroid is farther (m) are dropped")

    def __post_init__(self) -> None:
        if self.mode not in ("scaled", "fixed", "adaptive"):
            raise InputError(f"SegmentationConfig.mode must be 'scaled', 'fixed' or 'adaptive', got {self.mode!r}")
        if not self.jump_distance > 0:
            raise InputError(f"SegmentationConfig.jump_distance must be > 0, got {self.jump_distance}")
        if not self.jump_beams >= 0:
            raise InputError(f"SegmentationConfig.jump_beams must be >= 0, got {self.jump_beams}")
        if not self.min_extent >= 0:
            raise InputError(f"SegmentationConfig.min_extent must be >= 0, got {self.min_extent}")
        if not self.no_return_below >= 0:
            raise InputError(f"SegmentationConfig.no_return_below must be >= 0, got {self.no_return_below}")
        if not 0 < self.adaptive_lambda_deg < 90:
            raise InputError(f"SegmentationConfig.adaptive_lambda_deg must be in (0, 90), got {self.adaptive_lambda_deg}")
        if self.adaptive_noise < 0:
            raise InputError(f"SegmentationConfig.adaptive_noise must be >= 0, got {self.adaptive_noise}")
        if self.min_points < 1:
            raise InputError(f"SegmentationConfig.min_points must be >= 1, got {self.min_points}")
        if not self.max_width > 0:
            raise InputError(f"SegmentationConfig.max_width must be > 0, got {self.max_width}")
        if not self.max_range > 0:
            raise InputError(f"SegmentationConfig.max_range must be > 0, got {self.max_range}")


PAPER_SEGMENTATION = SegmentationConfig(mode="fixed", jump_distance=0.13, min_points=3, max_width=1.0)
"""The paper's and leg_tracker's segmentation (0.13 m jumps, 3 points), tuned to their 0.35 deg scanner: the
laser studies of the paper use it."""


@dataclass(frozen=True)
class Segments:
    """The clusters of a batch of scans, their points concatenated cluster after cluster.

    Attributes
    ----------
    points : ndarray of shape (n_points, 2), float64
        x, y (laser frame) of every clustered point; cluster ``k`` owns
        ``points[start[k]:start[k] + count[k]]``, in beam order.
    beam : ndarray of shape (n_points,), int64
        Beam index of each point in its scan.
    cluster : ndarray of shape (n_points,), int64
        Cluster index of each point.
    start, count : ndarray of shape (n_clusters,), int64
        Offset of each cluster's first point in ``points`` and its number of points.
    scan : ndarray of shape (n_clusters,), int64
        Index (in the batch) of the scan each cluster comes from.
    first_beam, last_beam : ndarray of shape (n_clusters,), int64
        Beam indices of P1 and Pn.
    prev_point, next_point : ndarray of shape (n_clusters, 2), float64
        The nearest returning point before P1 / after Pn in the same scan (any cluster,
        kept or not); NaN when there is none.
    prev_range, next_range : ndarray of shape (n_clusters,), float64
        Range of the beam just before P1 / just after Pn; NaN when that beam gave no
        return or lies outside the scan.
    n_scans : int
        Number of scans in the batch.
    angle_increment : float
        Angle between beams (rad, as signed in the scans) of the batch's scans.
    """

    points: np.ndarray
    beam: np.ndarray
    cluster: np.ndarray
    start: np.ndarray
    count: np.ndarray
    scan: np.ndarray
    first_beam: np.ndarray
    last_beam: np.ndarray
    prev_point: np.ndarray
    next_point: np.ndarray
    prev_range: np.ndarray
    next_range: np.ndarray
    n_scans: int
    angle_increment: float = 0.0

    @property
    def n_clusters(self) -> int:
        """Number of clusters."""
        return int(self.start.shape[0])

    def centroids(self) -> np.ndarray:
        """Mean x, y of each cluster, shape (n_clusters, 2)."""
        if self.n_clusters == 0:
            return np.zeros((0, 2))
        sums = np.add.reduceat(self.points, self.start, axis=0)
        return sums / self.count[:, None]

    def widths(self) -> np.ndarray:
        """Chord |P1 Pn| of each cluster (m), shape (n_clusters,)."""
        p1 = self.points[self.start]
        pn = self.points[self.start + self.count - 1]
        return np.hypot(pn[:, 0] - p1[:, 0], pn[:, 1] - p1[:, 1])

    def occluded(self) -> np.ndarray:
        """Whether the beam just before P1 or just after Pn returned from nearer than that end, shape (n_clusters,)."""
        if self.n_clusters == 0:
            return np.zeros(0, dtype=bool)
        r1 = np.hypot(*self.points[self.start].T)
        rn = np.hypot(*self.points[self.start + self.count - 1].T)
        return (np.nan_to_num(self.prev_range, nan=np.inf) < r1) | (np.nan_to_num(self.next_range, nan=np.inf) < rn)

    def cluster_points(self, k: int) -> np.ndarray:
        """Points of cluster ``k``, shape (count[k], 2)."""
        return self.points[self.start[k] : self.start[k] + self.count[k]]

    def labels_per_beam(self, scan_index: int, n_beams: int) -> np.ndarray:
        """Cluster index (within scan ``scan_index``'s clusters, 0-based) of every beam, -1 if none."""
        out = np.full(n_beams, -1, dtype=np.int64)
        ks = np.flatnonzero(self.scan == scan_index)
        for j, k in enumerate(ks):
            out[self.beam[self.start[k] : self.start[k] + self.count[k]]] = j
        return out


def _stack(scans: Sequence[LaserScan]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ranges, validity and angles of same-geometry scans, each (n_scans, n_beams)."""
    n = scans[0].n_beams
    for s in scans:
        if s.n_beams != n:
            raise InputError(f"scans of one batch must have the same number of beams ({s.n_beams} != {n})")
    ranges = np.stack([s.ranges for s in scans])
    valid = np.stack([s.valid() for s in scans])
    if all(s.angle_min == scans[0].angle_min and s.angle_increment == scans[0].angle_increment for s in scans):
        angles = np.broadcast_to(scans[0].angles(), ranges.shape)
    else:
        angles = np.stack([s.angles() for s in scans])
    return ranges, valid, angles


def segment_arrays(
    ranges: np.ndarray,
    valid: np.ndarray,
    angles: np.ndarray,
    angle_increment: float,
    config: SegmentationConfig,
) -> Segments:
    """Segment a batch of scans given as arrays.

    Parameters
    ----------
    ranges : ndarray of shape (n_scans, n_beams)
        Ranges (m); entries where ``valid`` is False are ignored.
    valid : ndarray of shape (n_scans, n_beams), bool
        Which beams returned.
    angles : ndarray of shape (n_scans, n_beams)
        Beam angles (rad).
    angle_increment : float
        Angle between beams (rad), for the adaptive threshold.
    config : SegmentationConfig

    Returns
    -------
    Segments
    """
    ranges = np.asarray(ranges, dtype=np.float64)
    valid = np.asarray(valid, dtype=bool)
    if config.no_return_below > 0 and valid.shape == ranges.shape:
        with np.errstate(invalid="ignore"):
            valid = valid & (ranges >= config.no_return_below)
    if ranges.ndim != 2 or valid.shape != ranges.shape or np.shape(angles) != ranges.shape:
        raise InputError(
            f"segment_arrays needs ranges, valid, angles of one shape (n_scans, n_beams); got "
            f"{ranges.shape}, {valid.shape}, {np.shape(angles)}"
        )
    n_scans, n_beams = ranges.shape
    r2 = np.where(valid, ranges, 0.0)
    r = r2.ravel()
    v = valid.ravel()
    angles = np.asarray(angles, dtype=np.float64)
    if n_scans > 1 and angles.strides[0] == 0:  # one geometry for the whole batch (broadcast rows)
        row = angles[0]
        x = (r2 * np.cos(row)).ravel()
        y = (r2 * np.sin(row)).ravel()
    else:
        a = angles.ravel()
        x = r * np.cos(a)
        y = r * np.sin(a)
    # Step 1: a link joins beam i and i+1 when both returned, lie in one scan and are close enough.
    dx = x[1:] - x[:-1]
    dy = y[1:] - y[:-1]
    gap = np.hypot(dx, dy)
    dphi = abs(float(angle_increment))
    if config.mode == "fixed":
        thr = config.jump_distance
    elif config.mode == "scaled":
        thr = np.maximum(np.minimum(r[1:], r[:-1]) * (config.jump_beams * dphi), config.jump_distance)
    else:
        lam = math.radians(config.adaptive_lambda_deg)
        factor = math.sin(dphi) / math.sin(max(lam - dphi, 1e-6))
        thr = np.minimum(r[1:], r[:-1]) * factor + config.adaptive_noise
    link = v[1:] & v[:-1] & (gap <= thr)
    if n_beams > 0:
        link[n_beams - 1 :: n_beams] = False  # never across the end of a scan
    # Step 2: runs of linked valid beams are clusters.
    vi = np.flatnonzero(v)
    if vi.size == 0:
        return _empty(n_scans, angle_increment)
    new = np.ones(vi.size, dtype=bool)
    new[1:] = ~link[vi[1:] - 1]
    run_start = np.flatnonzero(new)
    run_count = np.diff(np.append(run_start, vi.size))
    first_flat = vi[run_start]
    last_flat = vi[run_start + run_count - 1]
    # Step 3: drop clusters with too few points, too wide a chord, too far a centroid.
    chord = np.hypot(x[last_flat] - x[first_flat], y[last_flat] - y[first_flat])
    keep = (run_count >= config.min_points) & (chord <= config.max_width)
    scaled_extent = config.mode == "scaled" and config.min_extent > 0
    if np.isfinite(config.max_range) or scaled_extent:
        cx = np.add.reduceat(x[vi], run_start) / run_count
        cy = np.add.reduceat(y[vi], run_start) / run_count
        rc = np.hypot(cx, cy)
        keep &= rc <= config.max_range
        if scaled_extent:  # the beams of the cluster span at least min_extent metres at its range
            keep &= (run_count - 1) * rc * dphi >= config.min_extent
    # Neighbouring returning points of each run (from any run of the same scan).
    scan_of_run = first_flat // n_beams
    run_ids = np.arange(run_start.size)
    prev_run = run_ids - 1
    next_run = run_ids + 1
    has_prev = (prev_run >= 0) & (scan_of_run[np.maximum(prev_run, 0)] == scan_of_run)
    has_next = (next_run < run_start.size) & (scan_of_run[np.minimum(next_run, run_start.size - 1)] == scan_of_run)
    prev_flat = last_flat[np.maximum(prev_run, 0)]
    next_flat = first_flat[np.minimum(next_run, run_start.size - 1)]
    prev_point = np.where(has_prev[:, None], np.column_stack([x[prev_flat], y[prev_flat]]), np.nan)
    next_point = np.where(has_next[:, None], np.column_stack([x[next_flat], y[next_flat]]), np.nan)
    # Range of the raw beam right beside the cluster (NaN if no return or outside the scan).
    r_nan = np.where(v, r, np.nan)
    fb = first_flat % n_beams
    lb = last_flat % n_beams
    prev_range = np.where(fb > 0, r_nan[np.maximum(first_flat - 1, 0)], np.nan)
    next_range = np.where(lb < n_beams - 1, r_nan[np.minimum(last_flat + 1, r_nan.size - 1)], np.nan)

    k = np.flatnonzero(keep)
    count = run_count[k]
    start = np.zeros(k.size, dtype=np.int64)
    if k.size:
        start[1:] = np.cumsum(count)[:-1]
    # Gather the points of the kept runs.
    cluster = np.repeat(np.arange(k.size), count)
    offs = np.arange(cluster.size) - start[cluster]
    idx_valid = run_start[k][cluster] + offs
    flat = vi[idx_valid]
    return Segments(
        points=np.column_stack([x[flat], y[flat]]),
        beam=(flat % n_beams).astype(np.int64) if n_beams else flat,
        cluster=cluster.astype(np.int64),
        start=start,
        count=count.astype(np.int64),
        scan=scan_of_run[k].astype(np.int64),
        first_beam=fb[k].astype(np.int64),
        last_beam=lb[k].astype(np.int64),
        prev_point=prev_point[k],
        next_point=next_point[k],
        prev_range=prev_range[k],
        next_range=next_range[k],
        n_scans=n_scans,
        angle_increment=float(angle_increment),
    )


def _empty(n_scans: int, angle_increment: float = 0.0) -> Segments:
    zi = np.zeros(0, dtype=np.int64)
    return Segments(
        points=np.zeros((0, 2)),
        beam=zi,
        cluster=zi,
        start=zi,
        count=zi,
        scan=zi,
        first_beam=zi,
        last_beam=zi,
        prev_point=np.zeros((0, 2)),
        next_point=np.zeros((0, 2)),
        prev_range=np.zeros(0),
        next_range=np.zeros(0),
        n_scans=n_scans,
        angle_increment=float(angle_increment),
    )


def segment_scans(scans: Sequence[LaserScan], config: SegmentationConfig) -> Segments:
    """Segment a batch of scans of one geometry (same beam count).

    Parameters
    ----------
    scans : sequence of LaserScan
        Scans with the same ``n_beams`` (angles may differ).
    config : SegmentationConfig

    Returns
    -------
    Segments
        ``Segments.scan`` says which scan of ``scans`` each cluster came from.
    """
    if len(scans) == 0:
        return _empty(0)
    ranges, valid, angles = _stack(scans)
    return segment_arrays(ranges, valid, angles, scans[0].angle_increment, config)


def segment_scan(scan: LaserScan, config: SegmentationConfig) -> Segments:
    """Segment one scan; see :func:`segment_scans`."""
    return segment_scans([scan], config)
