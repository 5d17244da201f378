"""Statistics that put simulated range data beside real recordings.

Two families, each computed the same way on real and simulated data so that the
numbers can be compared directly:

* 2D laser clusters: the Euclidean clustering of the ``leg_tracker`` package
  (points closer than 0.13 m are linked, clusters of >= 3 points kept, a cluster's
  position is the mean of its points) and the shape of a cluster: its number of
  points, its width ``|P1 Pn|`` (first and last point in beam order) and its depth
  (largest distance of a point from the chord ``P1 Pn``).
* Organized depth frames (Kinect v1): valid-point density, the residual of local
  plane fits (the depth noise), the spacing of the discrete depth levels (the
  disparity quantisation), the missing returns at depth edges and the invalid
  image borders.

Everything takes and returns numpy arrays; nothing here knows whether the data
are real or simulated.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from lsn.errors import InputError
from lsn.scan import LaserScan

log = logging.getLogger(__name__)

__all__ = [
    "BinnedSummary",
    "ClusterShapes",
    "EdgeGaps",
    "arc_clusters",
    "binned_summary",
    "border_margins",
    "cluster_shapes",
    "depth_level_steps",
    "edge_gaps",
    "euclidean_clusters",
    "leg_clusters",
    "nan_fraction_vs_depth",
    "plane_patch_noise",
    "scan_clusters",
]


# ----------------------------------------------------------------------------- laser clusters


def euclidean_clusters(points: np.ndarray, radius: float = 0.13, min_points: int = 3) -> np.ndarray:
    """Euclidean clustering of 2D points: single linkage at distance ``< radius``.

    Parameters
    ----------
    points : ndarray of shape (n, 2)
    radius : float
        Two points closer than this (m) belong to one cluster (leg_tracker: 0.13 m).
    min_points : int
        Clusters with fewer points get label -1.

    Returns
    -------
    ndarray of shape (n,), int64
        Cluster label of every point, 0..k-1 numbered by each cluster's first point, -1 for none.
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"euclidean_clusters: points must have shape (n, 2), got {pts.shape}")
    if not radius > 0:
        raise InputError(f"euclidean_clusters: radius must be > 0, got {radius}")
    n = len(pts)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    pairs = cKDTree(pts).query_pairs(np.nextafter(radius, 0.0), output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])) if len(pairs) else ([], ([], [])),
                       shape=(n, n))
    _, comp = connected_components(graph, directed=False)
    counts = np.bincount(comp)
    keep = counts[comp] >= min_points
    # renumber the kept components in the order of their first point
    _, first = np.unique(comp, return_index=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    kept_rank = rank[comp]
    kept_ids = np.unique(kept_rank[keep])
    remap = np.full(len(order), -1, dtype=np.int64)
    remap[kept_ids] = np.arange(len(kept_ids))
    out = np.where(keep, remap[kept_rank], -1)
    return out.astype(np.int64)


def scan_clusters(scan: LaserScan, radius: float = 0.13, min_points: int = 3) -> list[np.ndarray]:
    """The Euclidean clusters of one scan, each its points (m, 2) in beam order.

    As ``leg_tracker``'s ``ScanProcessor``: a beam counts when ``range_min < r < range_max``.
    """
    r = scan.ranges
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(r) & (r > scan.range_min) & (r < scan.range_max)
    a = scan.angles()[ok]
    pts = np.column_stack([r[ok] * np.cos(a), r[ok] * np.sin(a)])
    labels = euclidean_clusters(pts, radius, min_points)
    return [pts[labels == k] for k in range(int(labels.max()) + 1 if len(labels) else 0)]


@dataclass(frozen=True)
class ClusterShapes:
    """Shape of a set of 2D laser clusters, one entry per cluster.

    Attributes
    ----------
    range : ndarray of shape (k,)
        Distance (m) of the cluster's centroid from the sensor.
    angle : ndarray of shape (k,)
        Bearing (rad) of the centroid.
    n_points, width, depth : ndarray of shape (k,)
        Number of points, ``|P1 Pn|`` (m), largest distance (m) of a point from the chord P1 Pn.
    """

    range: np.ndarray
    angle: np.ndarray
    n_points: np.ndarray
    width: np.ndarray
    depth: np.ndarray

    def __len__(self) -> int:
        return int(self.range.shape[0])

    @staticmethod
    def concatenate(parts: list[ClusterShapes]) -> ClusterShapes:
        """All clusters of ``parts`` in one set."""
        if not parts:
            return cluster_shapes([])
        return ClusterShapes(*(np.concatenate([getattr(p, f) for p in parts])
                               for f in ("range", "angle", "n_points", "width", "depth")))


def cluster_shapes(clusters: list[np.ndarray]) -> ClusterShapes:
    """Centroid range and bearing, point count, width and depth of each cluster (points (m, 2), beam order)."""
    k = len(clusters)
    rng_, ang, n, w, d = (np.zeros(k) for _ in range(5))
    for i, c in enumerate(clusters):
        c = np.asarray(c, dtype=np.float64)
        cen = c.mean(axis=0)
        rng_[i] = np.hypot(*cen)
        ang[i] = np.arctan2(cen[1], cen[0])
        n[i] = len(c)
        chord = c[-1] - c[0]
        w[i] = np.hypot(*chord)
        if w[i] > 1e-9:
            rel = c - c[0]
            d[i] = np.max(np.abs(rel[:, 0] * chord[1] - rel[:, 1] * chord[0])) / w[i]
        else:
            d[i] = np.max(np.hypot(*(c - c[0]).T))
    return ClusterShapes(rng_, ang, n, w, d)


def leg_clusters(scan: LaserScan, positions: np.ndarray, *, radius: float = 0.13, min_points: int = 3,
                 max_match: float = 0.05) -> tuple[ClusterShapes, np.ndarray]:
    """The clusters of ``scan`` that marked leg positions point at.

    Parameters
    ----------
    scan : LaserScan
    positions : ndarray of shape (n_legs, 2)
        Marked cluster positions (laser frame), e.g. ``/leg_cluster_positions`` of the leg bags.
    radius, min_points
        The clustering (see :func:`euclidean_clusters`).
    max_match : float
        A position whose nearest cluster centroid is farther than this (m) is left out.

    Returns
    -------
    shapes : ClusterShapes
        One entry per matched position.
    match_distance : ndarray of shape (n_legs,)
        Distance (m) from each position to the nearest cluster centroid (inf: no cluster).
    """
    pos = np.asarray(positions, dtype=np.float64).reshape(-1, 2)
    clusters = scan_clusters(scan, radius, min_points)
    if not clusters or not len(pos):
        return cluster_shapes([]), np.full(len(pos), np.inf)
    cen = np.array([c.mean(axis=0) for c in clusters])
    dist = np.hypot(pos[:, None, 0] - cen[None, :, 0], pos[:, None, 1] - cen[None, :, 1])
    nearest = dist.argmin(axis=1)
    md = dist[np.arange(len(pos)), nearest]
    chosen = [clusters[j] for j, m in zip(nearest, md) if m <= max_match]
    return cluster_shapes(chosen), md


def arc_clusters(scan: LaserScan, *, max_angle_deg: float = 15.0, max_range: float = 5.0, radius: float = 0.13,
                 min_points: int = 3) -> ClusterShapes:
    """The clusters whose centroid lies within ``+-max_angle_deg`` and ``max_range`` of the sensor.

    The automatic labelling of the leg_tracker positive bags: with one person walking
    in front of a still sensor, every such cluster is a leg.
    """
    shapes = cluster_shapes(scan_clusters(scan, radius, min_points))
    sel = (np.abs(shapes.angle) < np.radians(max_angle_deg)) & (shapes.range < max_range)
    return ClusterShapes(*(getattr(shapes, f)[sel] for f in ("range", "angle", "n_points", "width", "depth")))


# ----------------------------------------------------------------------------- binning


@dataclass(frozen=True)
class BinnedSummary:
    """Median and quartiles of a value per bin of another.

    Attributes
    ----------
    edges : ndarray of shape (n_bins + 1,)
    count : ndarray of shape (n_bins,), int64
    median, q25, q75, mean : ndarray of shape (n_bins,)
        NaN for bins with fewer than ``min_count`` samples.
    """

    edges: np.ndarray
    count: np.ndarray
    median: np.ndarray
    q25: np.ndarray
    q75: np.ndarray
    mean: np.ndarray

    @property
    def centres(self) -> np.ndarray:
        """Bin centres, shape (n_bins,)."""
        return 0.5 * (self.edges[1:] + self.edges[:-1])


def binned_summary(x: np.ndarray, values: np.ndarray, edges: np.ndarray, *, min_count: int = 5) -> BinnedSummary:
    """Median, quartiles and mean of ``values`` in bins ``edges`` of ``x`` (both shape (n,))."""
    x = np.asarray(x, dtype=np.float64).ravel()
    v = np.asarray(values, dtype=np.float64).ravel()
    edges = np.asarray(edges, dtype=np.float64)
    if x.shape != v.shape:
        raise InputError(f"binned_summary: x and values differ in shape: {x.shape} != {v.shape}")
    nb = len(edges) - 1
    if nb < 1:
        raise InputError("binned_summary: need at least two bin edges")
    idx = np.digitize(x, edges) - 1
    count = np.zeros(nb, dtype=np.int64)
    med, q25, q75, mean = (np.full(nb, np.nan) for _ in range(4))
    for b in range(nb):
        s = v[(idx == b) & np.isfinite(v)]
        count[b] = len(s)
        if len(s) >= min_count:
            q25[b], med[b], q75[b] = np.percentile(s, [25, 50, 75])
            mean[b] = s.mean()
    return BinnedSummary(edges, count, med, q25, q75, mean)


# ----------------------------------------------------------------------------- depth frames


def _depth(points: np.ndarray) -> np.ndarray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 3:
        raise InputError(f"expected an organized cloud of shape (h, w, 3), got {p.shape}")
    return p[..., 2]


def plane_patch_noise(points: np.ndarray, patch: int = 8, *, min_valid: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Depth noise from plane fits on small image patches.

    The organized cloud is cut into ``patch`` x ``patch`` pixel tiles; in each tile whose
    valid fraction is at least ``min_valid``, the plane ``z = a x + b y + c`` is fitted to
    the points by least squares and the standard deviation of the depth residual is
    taken. On flat surfaces that residual is the sensor's depth noise (its random
    part plus the quantisation); tiles across edges give larger values, so callers take
    a median per depth bin.

    Parameters
    ----------
    points : ndarray of shape (h, w, 3)
        Organized cloud in the camera frame (z forward), NaN where nothing was seen.
    patch : int
    min_valid : float
        Fraction of the tile's pixels that must be valid.

    Returns
    -------
    depth : ndarray of shape (n_tiles,)
        Mean depth of each used tile (m).
    residual_std : ndarray of shape (n_tiles,)
        Standard deviation of the depth residual of the plane fit (m).
    """
    p = np.asarray(points, dtype=np.float64)
    _depth(p)
    h, w = p.shape[:2]
    th, tw = h // patch, w // patch
    tiles = p[: th * patch, : tw * patch].reshape(th, patch, tw, patch, 3).transpose(0, 2, 1, 3, 4)
    tiles = tiles.reshape(th * tw, patch * patch, 3)
    valid = np.isfinite(tiles).all(axis=2)
    use = (valid.mean(axis=1) >= min_valid) & (valid.sum(axis=1) >= 6)
    t, ok = tiles[use], valid[use].astype(np.float64)
    if len(t) == 0:
        return np.zeros(0), np.zeros(0)
    q = np.where(ok[..., None] > 0, t, 0.0)
    # centre x, y, z per tile for a well-conditioned fit, then solve the 3x3 normal equations of every tile at once
    m = ok.sum(axis=1)
    cen = q.sum(axis=1) / m[:, None]
    d = (q - cen[:, None, :]) * ok[..., None]
    a = np.concatenate([d[..., :2], ok[..., None]], axis=2)  # columns x, y, 1 (zero rows where invalid)
    ata = np.einsum("kni,knj->kij", a, a) + 1e-12 * np.eye(3)
    atz = np.einsum("kni,kn->ki", a, d[..., 2])
    coef = np.linalg.solve(ata, atz[..., None])[..., 0]
    res = (d[..., 2] - np.einsum("kni,ki->kn", a, coef)) * ok
    std = np.sqrt((res**2).sum(axis=1) / np.maximum(m - 3, 1))
    return cen[:, 2], std


def depth_level_steps(depth: np.ndarray, *, max_step: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """The spacing of the discrete depth levels in a set of depth values.

    A structured-light camera measures disparity in fixed steps, so its depths take
    discrete values whose spacing grows with ``z^2``. The distinct finite values are
    sorted and the gaps between neighbours returned with the depth between them.

    Parameters
    ----------
    depth : ndarray, any shape
        Depths (m); NaN ignored.
    max_step : float
        Gaps larger than this (m: holes in the scene's depth distribution, not levels) are dropped.

    Returns
    -------
    z : ndarray of shape (k,)
        Midpoint of each gap (m).
    step : ndarray of shape (k,)
        Gap between consecutive distinct depth values (m).
    """
    z = np.asarray(depth, dtype=np.float64).ravel()
    u = np.unique(np.round(z[np.isfinite(z)], 6))
    if len(u) < 2:
        return np.zeros(0), np.zeros(0)
    step = np.diff(u)
    mid = 0.5 * (u[1:] + u[:-1])
    keep = step <= max_step
    return mid[keep], step[keep]


def nan_fraction_vs_depth(points: np.ndarray, patch: int = 16, *, min_valid: float = 0.1) -> tuple[np.ndarray, np.ndarray]:
    """Fraction of missing returns per image tile, with the tile's median valid depth.

    Parameters
    ----------
    points : ndarray of shape (h, w, 3)
    patch : int
        Tile size (px).
    min_valid : float
        Tiles with a smaller valid fraction have no depth to bin by and are left out.

    Returns
    -------
    depth : ndarray of shape (n_tiles,)
        Median depth of the valid pixels of each tile (m).
    nan_fraction : ndarray of shape (n_tiles,)
    """
    z = _depth(points)
    h, w = z.shape
    th, tw = h // patch, w // patch
    t = z[: th * patch, : tw * patch].reshape(th, patch, tw, patch).transpose(0, 2, 1, 3).reshape(th * tw, -1)
    valid = np.isfinite(t)
    frac = valid.mean(axis=1)
    use = frac >= min_valid
    med = np.array([np.median(row[ok]) for row, ok in zip(t[use], valid[use])])
    return med, 1.0 - frac[use]


def border_margins(points: np.ndarray, *, min_row_valid: float = 0.05) -> dict[str, int]:
    """Width (px) of the invalid band along each image border.

    For the left and right borders, the median over rows (that have at least
    ``min_row_valid`` valid pixels) of the first and last valid column; top and
    bottom likewise over columns.

    Returns
    -------
    dict with keys "left", "right", "top", "bottom" (px).
    """
    valid = np.isfinite(_depth(points))
    h, w = valid.shape
    out: dict[str, int] = {}
    for axis, (lo_key, hi_key), size in ((1, ("left", "right"), w), (0, ("top", "bottom"), h)):
        v = valid if axis == 1 else valid.T
        rows = v[v.mean(axis=1) >= min_row_valid]
        if len(rows) == 0:
            out[lo_key] = out[hi_key] = size
            continue
        first = rows.argmax(axis=1)
        last = size - 1 - rows[:, ::-1].argmax(axis=1)
        out[lo_key] = int(np.median(first))
        out[hi_key] = int(np.median(size - 1 - last))
    return out


@dataclass(frozen=True)
class EdgeGaps:
    """Depth discontinuities along image rows or columns, and the missing returns at them.

    Attributes
    ----------
    n_edges : int
        Discontinuities found: valid pixels ``i`` and ``j > i`` on one row (column), with only
        missing pixels between them (at most ``max_gap``), whose depths differ by more
        than the jump threshold.
    n_bridged : int
        Of those, how many have at least one missing pixel between the two sides.
    gap_px : ndarray of shape (n_bridged,)
        Number of missing pixels across each bridged discontinuity.
    z_near, z_far : ndarray of shape (n_bridged,)
        Depth of the near and far side (m).
    near_right : ndarray of shape (n_bridged,), bool
        Whether the near (foreground) side lies right of the gap (larger column / row index).
    n_near_right, n_bridged_near_right : int
        Discontinuities (all, bridged) with the near side to the right.
    """

    n_edges: int
    n_bridged: int
    gap_px: np.ndarray
    z_near: np.ndarray
    z_far: np.ndarray
    near_right: np.ndarray
    n_near_right: int
    n_bridged_near_right: int

    @property
    def bridged_fraction(self) -> float:
        """Fraction of the discontinuities with missing returns between their sides."""
        return self.n_bridged / self.n_edges if self.n_edges else float("nan")


def edge_gaps(points: np.ndarray, *, axis: int = 1, jump: float = 0.05, min_jump: float = 0.10,
              max_gap: int = 40) -> EdgeGaps:
    """The depth discontinuities of an organized cloud and the missing returns between their sides.

    Parameters
    ----------
    points : ndarray of shape (h, w, 3)
    axis : int
        1: along rows (left-right, the direction of the Kinect's projector baseline); 0: along columns.
    jump, min_jump : float
        A discontinuity: depths of the two sides differ by more than ``jump`` times the near
        depth and by more than ``min_jump`` metres.
    max_gap : int
        Longest run of missing pixels (px) that still counts as one discontinuity.

    Returns
    -------
    EdgeGaps
    """
    z = _depth(points)
    if axis not in (0, 1):
        raise InputError(f"edge_gaps: axis must be 0 or 1, got {axis}")
    if axis == 0:
        z = z.T
    gaps, zn, zf, nr = [], [], [], []
    n_edges = n_near_right = n_br_near_right = 0
    for row in z:
        idx = np.flatnonzero(np.isfinite(row))
        if len(idx) < 2:
            continue
        i0, i1 = idx[:-1], idx[1:]
        g = i1 - i0 - 1
        a, b = row[i0], row[i1]
        near = np.minimum(a, b)
        is_edge = (np.abs(a - b) > np.maximum(jump * near, min_jump)) & (g <= max_gap)
        n_edges += int(is_edge.sum())
        right = b < a
        n_near_right += int((is_edge & right).sum())
        br = is_edge & (g > 0)
        n_br_near_right += int((br & right).sum())
        gaps.append(g[br])
        zn.append(near[br])
        zf.append(np.maximum(a, b)[br])
        nr.append(right[br])
    gap_px = _cat(gaps, np.int64)
    return EdgeGaps(n_edges, int(len(gap_px)), gap_px, _cat(zn, np.float64), _cat(zf, np.float64), _cat(nr, bool),
                    n_near_right, n_br_near_right)


def _cat(parts: list[np.ndarray], dtype: type) -> np.ndarray:
    return np.concatenate(parts).astype(dtype) if parts else np.zeros(0, dtype)
