"""Geometric features of laser clusters, in named sets with a recorded layout.

Sets (:data:`FEATURE_SETS`):

* ``"paper"`` -- Aguirre and Garcia-Silvente (2019): the contour (the chain of points
  P1..Pn resampled at ``contour_points`` equal arc-length steps, each given by its
  signed offset from the chord P1 Pn, positive towards the sensor), the width
  |P1 Pn| and the depth (largest distance of a point from the line P1 Pn).
* ``"arras"`` -- Arras, Mozos and Burgard (2007): number of points, standard deviation,
  mean deviation from the median, jump distances to the preceding and succeeding
  segments, width, linearity, circularity, radius of the fitted circle, boundary
  length, boundary regularity, mean curvature, mean angular difference.
* ``"leg_tracker"`` -- ``"arras"`` plus the leg_tracker additions: distance to the
  sensor and the occluded-left / occluded-right flags.
* ``"all"`` -- ``"leg_tracker"`` plus the paper's contour and depth.
* ``"scanner"`` (the default) -- features that do not change with the scanner's beam count or angular
  step: width, spread (std, mean deviation from the median), the circle's radius, RMS residuals of the
  line and the circle (not their sums, which grow with the point count), jumps, distance, occlusion
  flags, the beams' span in metres (``extent``: (last beam - first beam) * step * range), the share of
  the beams inside that span which returned (``fill``) and the shape: the offset from the chord at
  ``contour_points - 2`` equal angular fractions of the cluster (``profile_*``, beam order, so range
  noise cannot reorder it) and its largest offset (``profile_depth``), after averaging each point with
  its neighbours within ``smooth_width`` metres (fine scanners give many noisy points, coarse ones few).
  The point count and the per-point boundary statistics of Arras et al. (length, regularity, curvature,
  angular difference) are left out: they measure the beam density and the range noise, not the object.

Every feature is computed for all clusters of a :class:`~lsn.laser.segmentation.Segments`
at once (sums by ``np.add.reduceat``; one batched 3x3 solve for the circles).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.config import field
from lsn.errors import InputError
from lsn.laser.segmentation import Segments

ARRAS = (
    "n_points",
    "std",
    "mean_median_dev",
    "jump_prev",
    "jump_next",
    "width",
    "linearity",
    "circularity",
    "radius",
    "boundary_length",
    "boundary_regularity",
    "mean_curvature",
    "mean_angular_diff",
)
LEG_TRACKER_EXTRA = ("distance", "occluded_left", "occluded_right")
SCANNER_BASE = (
    "width", "std", "mean_median_dev", "radius", "rms_line", "rms_circle", "jump_prev", "jump_next",
    "distance", "occluded_left", "occluded_right", "extent", "fill", "profile_depth",
)


def profile_names(n: int) -> tuple[str, ...]:
    """Names of the ``n - 2`` inner profile samples of the ``"scanner"`` set."""
    return tuple(f"profile_{i}" for i in range(1, n - 1))


def contour_names(n: int) -> tuple[str, ...]:
    """Names of the ``n`` contour features."""
    return tuple(f"contour_{i}" for i in range(n))


def feature_names(set_name: str, contour_points: int = 8) -> tuple[str, ...]:
    """The layout (ordered column names) of feature set ``set_name``."""
    if set_name == "paper":
        return contour_names(contour_points) + ("width", "depth")
    if set_name == "arras":
        return ARRAS
    if set_name == "leg_tracker":
        return ARRAS + LEG_TRACKER_EXTRA
    if set_name == "all":
        return ARRAS + LEG_TRACKER_EXTRA + contour_names(contour_points) + ("depth",)
    if set_name == "scanner":
        return SCANNER_BASE + profile_names(contour_points)
    raise InputError(f"unknown feature set {set_name!r}; known: {', '.join(FEATURE_SETS)}")


FEATURE_SETS = ("paper", "arras", "leg_tracker", "all", "scanner")


@dataclass(frozen=True)
class FeatureConfig:
    """Which features describe a cluster."""

    set: str = field(
        "scanner", description="feature set: 'scanner' (independent of the beam count), 'paper', 'arras', "
        "'leg_tracker' or 'all'")
    contour_points: int = field(8, description="samples of the contour vector (paper set; the scanner set's "
                                "profile keeps the inner contour_points - 2)")
    smooth_width: float = field(
        0.03, description="scanner set: each point is averaged with its neighbours within this width (m, in "
        "beam spacings at the cluster's range) before the profile is sampled")
    no_neighbour_jump: float = field(
        10.0, description="jump distance (m) used when a cluster has no returning neighbour on that side"
    )

    def __post_init__(self) -> None:
        if self.set not in FEATURE_SETS:
            raise InputError(f"FeatureConfig.set: unknown feature set {self.set!r}; known: {', '.join(FEATURE_SETS)}")
        if self.contour_points < 2:
            raise InputError(f"FeatureConfig.contour_points must be >= 2, got {self.contour_points}")
        if self.set == "scanner" and self.contour_points < 3:
            raise InputError(f"FeatureConfig.contour_points must be >= 3 for the scanner set, got {self.contour_points}")
        if not self.smooth_width >= 0:
            raise InputError(f"FeatureConfig.smooth_width must be >= 0, got {self.smooth_width}")

    @property
    def names(self) -> tuple[str, ...]:
        """The feature layout."""
        return feature_names(self.set, self.contour_points)


def _sum(values: np.ndarray, seg: Segments) -> np.ndarray:
    return np.add.reduceat(values, seg.start, axis=0)


def _tuple_mask(seg: Segments, lag: int) -> np.ndarray:
    """For each point i < n - lag: do points i..i+lag lie in one cluster? Shape (n - lag,)."""
    return seg.cluster[:-lag] == seg.cluster[lag:]


def _pair_sums(values: np.ndarray, seg: Segments, lag: int, ok: np.ndarray) -> np.ndarray:
    """Per-cluster sum of ``values`` over within-cluster tuples of ``lag + 1`` consecutive points.

    ``values`` has one entry per point i (describing points i..i+lag), shape (n - lag,);
    ``ok`` is :func:`_tuple_mask`. Clusters are contiguous, so the sums are one ``reduceat``.
    """
    w = np.zeros(seg.points.shape[0])
    w[: values.shape[0]] = np.where(ok, values, 0.0)
    return np.add.reduceat(w, seg.start)


def _profile(
    seg: Segments, p1: np.ndarray, pn: np.ndarray, width: np.ndarray, spacing: np.ndarray, config: FeatureConfig
) -> dict[str, np.ndarray]:
    """The scanner set's profile: smoothed offsets from the chord at equal fractions of the beam span.

    ``spacing`` (n_clusters,) is the distance between neighbouring beams at each cluster's range (m).
    Returns ``profile_depth`` and ``profile_1 .. profile_{k-2}``, each of shape (n_clusters,).
    """
    pts = seg.points
    cid = seg.cluster
    m = seg.n_clusters
    k = config.contour_points
    # chord frame: v towards the sensor
    u = (pn - p1) / np.maximum(width, 1e-12)[:, None]
    v = np.column_stack([-u[:, 1], u[:, 0]])
    flip = np.einsum("ij,ij->i", v, -0.5 * (p1 + pn)) < 0
    v[flip] *= -1.0
    off = np.einsum("ij,ij->i", pts - p1[cid], v[cid])
    # moving average over +-h points, h from the smoothing width in beam spacings, clipped to the cluster
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.where(spacing > 0, np.floor(0.5 * config.smooth_width / spacing), 0.0)
    h = np.clip(np.nan_to_num(h), 0, np.maximum((seg.count - 1) // 2, 0)).astype(np.int64)
    idx = np.arange(pts.shape[0])
    first = seg.start[cid]
    last = first + seg.count[cid] - 1
    lo = np.maximum(idx - h[cid], first)
    hi = np.minimum(idx + h[cid], last)
    cs = np.concatenate([[0.0], np.cumsum(off)])
    smooth = (cs[hi + 1] - cs[lo]) / (hi - lo + 1)
    out = {"profile_depth": np.maximum.reduceat(np.abs(smooth), seg.start)}
    # sample at equal fractions of the beam span (beam order is monotonic, whatever the range noise)
    span = np.maximum(seg.last_beam - seg.first_beam, 1).astype(np.float64)
    t = (seg.beam - seg.first_beam[cid]) / span[cid]
    key = 2.0 * cid + t  # increasing through the batch: cluster c spans [2c, 2c + 1]
    q = np.linspace(0.0, 1.0, k)[1:-1]
    target = ((2.0 * np.arange(m))[:, None] + q[None, :]).ravel()
    right = np.searchsorted(key, target, side="left")
    f_rep = np.repeat(seg.start, k - 2)
    l_rep = np.repeat(seg.start + seg.count - 1, k - 2)
    right = np.clip(right, f_rep, l_rep)
    left = np.maximum(right - 1, f_rep)
    gap = key[right] - key[left]
    with np.errstate(divide="ignore", invalid="ignore"):
        w = np.where(gap > 0, (target - key[left]) / gap, 0.0)
    w = np.clip(w, 0.0, 1.0)
    prof = ((1 - w) * smooth[left] + w * smooth[right]).reshape(m, k - 2)
    for i in range(k - 2):
        out[f"profile_{i + 1}"] = prof[:, i]
    return out


def compute_features(seg: Segments, config: FeatureConfig) -> np.ndarray:
    """Feature matrix of all clusters.

    Parameters
    ----------
    seg : Segments
    config : FeatureConfig

    Returns
    -------
    ndarray of shape (n_clusters, len(config.names)), float64
        Columns in the order of ``config.names``; every value is finite.
    """
    names = config.names
    m = seg.n_clusters
    if m == 0:
        return np.zeros((0, len(names)))
    need = set(names)
    out: dict[str, np.ndarray] = {}
    pts = seg.points
    cid = seg.cluster
    n = seg.count.astype(np.float64)
    mean = _sum(pts, seg) / n[:, None]
    d = pts - mean[cid]  # centred points
    p1 = pts[seg.start]
    pn = pts[seg.start + seg.count - 1]
    chord = pn - p1
    width = np.hypot(chord[:, 0], chord[:, 1])
    out["n_points"] = n
    out["width"] = width
    out["distance"] = np.hypot(mean[:, 0], mean[:, 1])

    # Spread about the centroid and the median.
    sq = _sum(np.einsum("ij,ij->i", d, d), seg)
    out["std"] = np.sqrt(sq / np.maximum(n - 1.0, 1.0))
    if "mean_median_dev" in need:
        med = np.empty((m, 2))
        lo = seg.start + (seg.count - 1) // 2
        hi = seg.start + seg.count // 2
        for j in range(2):
            # Sort every cluster's values at once: key = cluster * span + (value - min), values recovered exactly
            # up to float rounding (about 1e-9 m for a batch of thousands of scans).
            vj = pts[:, j]
            vmin = float(vj.min())
            span = float(vj.max()) - vmin + 1.0
            base = cid * span
            sv = np.sort(base + (vj - vmin)) - base + vmin  # base is non-decreasing, so it aligns after sorting
            med[:, j] = 0.5 * (sv[lo] + sv[hi])
        dm = pts - med[cid]
        out["mean_median_dev"] = _sum(np.hypot(dm[:, 0], dm[:, 1]), seg) / n

    # Jumps to the neighbouring returning points.
    if "jump_prev" in need or "jump_next" in need:
        jp = np.hypot(*(p1 - seg.prev_point).T)
        jn = np.hypot(*(pn - seg.next_point).T)
        out["jump_prev"] = np.where(np.isfinite(jp), jp, config.no_neighbour_jump)
        out["jump_next"] = np.where(np.isfinite(jn), jn, config.no_neighbour_jump)

    # Linearity: sum of squared residuals of the total-least-squares line (smallest eigenvalue of the scatter).
    if need & {"linearity", "rms_line"}:
        sxx = _sum(d[:, 0] * d[:, 0], seg)
        syy = _sum(d[:, 1] * d[:, 1], seg)
        sxy = _sum(d[:, 0] * d[:, 1], seg)
        tr = sxx + syy
        det = sxx * syy - sxy * sxy
        disc = np.sqrt(np.maximum(tr * tr / 4.0 - det, 0.0))
        out["linearity"] = np.maximum(tr / 2.0 - disc, 0.0)
        out["rms_line"] = np.sqrt(out["linearity"] / n)

    # Circle fit (Kasa): x^2 + y^2 + a x + b y + c = 0 on centred points; one batched 3x3 solve.
    if need & {"radius", "circularity", "rms_circle"}:
        zx, zy = d[:, 0], d[:, 1]
        xx, yy = zx * zx, zy * zy
        z2 = xx + yy
        st = seg.start
        sxx = np.add.reduceat(xx, st)
        syy = np.add.reduceat(yy, st)
        sxy = np.add.reduceat(zx * zy, st)
        sx = np.zeros(m)  # the points are centred
        sy = np.zeros(m)
        szx = np.add.reduceat(z2 * zx, st)
        szy = np.add.reduceat(z2 * zy, st)
        sz = sxx + syy
        a_mat = np.empty((m, 3, 3))
        a_mat[:, 0] = np.column_stack([sxx, sxy, sx])
        a_mat[:, 1] = np.column_stack([sxy, syy, sy])
        a_mat[:, 2] = np.column_stack([sx, sy, n])
        rhs = -np.column_stack([szx, szy, sz])
        # Collinear points (a singular scatter) lie on an infinitely large circle.
        collinear = (sxx * syy - sxy * sxy) <= 1e-10 * (sxx + syy) ** 2 + 1e-30
        a_mat[collinear] = np.eye(3)
        sol = np.linalg.solve(a_mat, rhs[:, :, None])[:, :, 0]
        cx, cy = -sol[:, 0] / 2.0, -sol[:, 1] / 2.0
        rad2 = cx * cx + cy * cy - sol[:, 2]
        radius = np.sqrt(np.maximum(rad2, 0.0))
        big = 1e3
        bad = collinear | ~np.isfinite(radius) | (radius > big)
        radius = np.where(bad, big, radius)
        cx = np.where(bad, 0.0, cx)
        cy = np.where(bad, 0.0, cy)
        dist_c = np.hypot(zx - cx[cid], zy - cy[cid])
        circ = _sum((radius[cid] - dist_c) ** 2, seg)
        out["radius"] = radius
        # For a line the "circle" is at infinity; use the line residual there.
        out["circularity"] = np.where(bad, out.get("linearity", circ), circ)
        out["rms_circle"] = np.sqrt(out["circularity"] / n)

    # Boundary: the polyline P1..Pn.
    if need & {"boundary_length", "boundary_regularity", "mean_curvature", "mean_angular_diff"}:
        cnt = np.maximum(n - 1.0, 1.0)
        if pts.shape[0] > 1:
            ok1 = _tuple_mask(seg, 1)
            dif = pts[1:] - pts[:-1]
            step = np.sqrt(dif[:, 0] * dif[:, 0] + dif[:, 1] * dif[:, 1])
            sl = _pair_sums(step, seg, 1, ok1)
            sl2 = _pair_sums(step * step, seg, 1, ok1)
        else:
            sl = sl2 = np.zeros(m)
        out["boundary_length"] = sl
        meanstep = sl / cnt
        out["boundary_regularity"] = np.sqrt(np.maximum(sl2 / cnt - meanstep**2, 0.0))
        if pts.shape[0] > 2:
            ok2 = _tuple_mask(seg, 2)
            ab = dif[:-1]
            bc = dif[1:]
            lab = step[:-1]
            lbc = step[1:]
            ca = pts[:-2] - pts[2:]
            lca = np.sqrt(ca[:, 0] * ca[:, 0] + ca[:, 1] * ca[:, 1])
            cross = ab[:, 0] * bc[:, 1] - ab[:, 1] * bc[:, 0]
            dot = ab[:, 0] * bc[:, 0] + ab[:, 1] * bc[:, 1]
            denom = lab * lbc * lca
            with np.errstate(divide="ignore", invalid="ignore"):
                curv = np.where(denom > 0, 2.0 * np.abs(cross) / denom, 0.0)  # 1 / circumradius
            ang = np.arctan2(np.abs(cross), dot)  # angle between P(i-1)P(i) and P(i)P(i+1)
            c3 = np.maximum(n - 2.0, 1.0)
            out["mean_curvature"] = _pair_sums(curv, seg, 2, ok2) / c3
            out["mean_angular_diff"] = _pair_sums(ang, seg, 2, ok2) / c3
        else:
            out["mean_curvature"] = np.zeros(m)
            out["mean_angular_diff"] = np.zeros(m)

    # Occlusion: the beam just outside the cluster returned from nearer than the cluster's end.
    if "occluded_left" in need:
        r1 = np.hypot(*p1.T)
        rn = np.hypot(*pn.T)
        with np.errstate(invalid="ignore"):
            out["occluded_right"] = (np.nan_to_num(seg.prev_range, nan=np.inf) < r1).astype(np.float64)
            out["occluded_left"] = (np.nan_to_num(seg.next_range, nan=np.inf) < rn).astype(np.float64)

    # The scanner set: beam span, fill and the smoothed profile at equal angular fractions.
    if need & {"extent", "fill", "profile_depth"} or any(k.startswith("profile_") for k in need):
        step = abs(float(seg.angle_increment))
        span = (seg.last_beam - seg.first_beam).astype(np.float64)
        out["extent"] = span * step * out["distance"]
        out["fill"] = n / (span + 1.0)
        out.update(_profile(seg, p1, pn, width, out["distance"] * step, config))

    # The paper's depth and contour, in the chord frame (u along P1->Pn, v towards the sensor).
    if "depth" in need or any(k.startswith("contour_") for k in need):
        u = chord / np.maximum(width, 1e-12)[:, None]
        v = np.column_stack([-u[:, 1], u[:, 0]])
        mid = 0.5 * (p1 + pn)
        flip = np.einsum("ij,ij->i", v, -mid) < 0  # make v point towards the sensor (origin)
        v[flip] *= -1.0
        off = np.einsum("ij,ij->i", pts - p1[cid], v[cid])  # signed distance from the chord line
        depth_abs = np.abs(off)
        out["depth"] = np.maximum.reduceat(depth_abs, seg.start)
        k = config.contour_points
        if pts.shape[0] > 1:
            step = np.hypot(*(pts[1:] - pts[:-1]).T)
            step = np.where(cid[1:] == cid[:-1], step, 0.0)
            cum = np.concatenate([[0.0], np.cumsum(step)])
            cum0 = cum - cum[seg.start][cid]
            total = cum0[seg.start + seg.count - 1]
            t = np.where(total[cid] > 0, cum0 / np.where(total > 0, total, 1.0)[cid], 0.0)
        else:
            t = np.zeros(pts.shape[0])
        # Keys increase through the whole batch: cluster c spans [2c, 2c+1].
        key = 2.0 * cid + t
        q = np.linspace(0.0, 1.0, k)
        target = (2.0 * np.arange(m))[:, None] + q[None, :]
        hi = np.searchsorted(key, target.ravel(), side="left")
        last = (seg.start + seg.count - 1)[:, None].repeat(k, axis=1).ravel()
        first = seg.start[:, None].repeat(k, axis=1).ravel()
        hi = np.clip(hi, first, last)
        lo = np.maximum(hi - 1, first)
        span = key[hi] - key[lo]
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.where(span > 0, (target.ravel() - key[lo]) / span, 0.0)
        w = np.clip(w, 0.0, 1.0)
        prof = ((1 - w) * off[lo] + w * off[hi]).reshape(m, k)
        for i in range(k):
            out[f"contour_{i}"] = prof[:, i]
    feats = np.column_stack([out[name] for name in names])
    return np.nan_to_num(feats, nan=0.0, posinf=config.no_neighbour_jump, neginf=-config.no_neighbour_jump)
