"""Euclidean clustering inside each layer: connected components of a radius graph.

Two points of the same layer are linked when they are at most ``threshold`` apart (the
paper: 2 x the voxel size); a cluster is a connected component with at least
``min_size`` points. Two ways to find the links (``ClusteringConfig.method``):

* ``"radius"``: every pair within the threshold (``cKDTree.query_pairs``), exact;
* ``"grid"``: pairs of voxels in 26-neighbouring cells whose centroids are within the
  threshold (13 table lookups, no tree). With a threshold of 2 cells it misses only links
  between voxels two cells apart with an empty cell between them, i.e. across a gap, so it
  can only split what ``"radius"`` joins, never join more; it is the fast choice.

Far from a structured-light sensor the surface is not continuous: a Kinect measures depth
in disparity steps that grow with the square of the range (about 2.9 mm x r^2 for a Kinect
v1: 5 cm at 4.2 m, 7 cm at 5 m), so beyond ~4 m one body is a stack of depth planes more than
one 3 cm voxel apart, and a fixed 6 cm link cuts a person into a dozen slivers per layer.
``range_step`` (default 0: off) widens the link of a voxel to ``range_link`` depth steps at its
range where that exceeds ``threshold`` (a pair links within the larger of its two links): the
``"grid"`` method then also looks up the 5x5x5 shell around those far voxels, ``"radius"``
queries a KD-tree over them. Measured on held-out simulated rooms (a Kinect v1,
``range_step = lsn.rgbd.config.KINECT_V1_DEPTH_STEP``): a person at 4.6 m becomes 7 clusters
over 7 layers instead of 22. On its own it did not raise the detection rates: the far slivers,
joined, are still flat sensor-facing planes to the normals. With the far normals of
:mod:`lsn.rgbd.normals` (the same ``range_step``) it does, and the shipped detector uses both
(``lsn.rgbd.config``); the 5x5x5 shell pairs are computed once for both
(:func:`lsn.voxel_grid.shell_pairs`).

Components come from ``scipy.sparse.csgraph.connected_components``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from lsn.config import field
from lsn.errors import InputError
from lsn.rgbd.sorting import stable_argsort
from lsn.voxel_grid import NeighbourPairs, shell_pairs

ANCHOR_DEPTH = 0.3
"""m: how far along the line of sight an anchor may lie from a too-wide cluster (its centroid; or, from
``split_oblique_min_layer`` up, for anchors above, its points across from the anchor)."""


@dataclass(frozen=True)
class ClusteringConfig:
    """Euclidean clustering per layer."""

    threshold: float = field(0.06, description="link distance (m); the paper uses 2 x grid size")
    min_size: int = field(10, description="points (voxels) a cluster needs; smaller ones are dropped")
    method: Literal["radius", "grid"] = field("radius", description="exact radius graph (cKDTree) or 26-neighbour voxel links")
    range_step: float = field(
        0.0, description="sensor's depth step per squared metre of range (m/m^2; Kinect v1 ~0.0029); 0: a fixed link distance"
    )
    range_link: float = field(1.3, description="a far voxel links up to this many depth steps of its range away")
    split_width: float = field(
        0.45, description="clusters wider than this (m, across the line of sight) are cut where two bodies meet; 0: never"
    )
    split_max_width: float = field(2.6, description="clusters wider than this (m) are not cut (walls, long furniture)")
    split_min_part: float = field(0.2, description="a cut leaves parts at least this wide (m)")
    split_min_notch: float = field(
        0.05, description="a cut needs the front to recede this much (m) behind both sides, or a gap or step as deep"
    )
    split_anchors: bool = field(
        True,
        description="cut a too-wide cluster between the narrower clusters one or two layers above and below it that lie "
        "in it at least split_anchor_gap apart across the line of sight (the bodies whose parts it joins); "
        "the notch cut where there are no two",
    )
    split_anchor_gap: float = field(0.25, description="anchors this far apart across the line of sight (m) are two bodies")
    split_anchor_size: int = field(30, description="when the anchors of at least this many points (voxels) make two "
                                   "groups, they alone cut: a hand or a sliver between two bodies does not chain them into "
                                   "one (0: every anchor counts)")
    split_propagate: bool = field(
        True,
        description="cut the too-wide clusters top layer first, the parts of each cut (at most split_width wide) "
        "anchors of the layers below: a row of people touching from hips to shoulders is cut from their heads down",
    )
    split_propagate_min_layer: int = field(
        2, description="the lowest layer the parts of a cut anchor (with 25 cm layers from 5 cm, layer 2 holds the hips: "
        "legs below stand apart anyway, and the seat and legs of a chair beside a sitter are no bodies)",
    )
    split_oblique_min_layer: int = field(
        4, description="from this layer up (with 25 cm layers from 5 cm: the chest, above desks), an anchor from a layer "
        "above lies in a too-wide cluster within 0.3 m along the line of sight of the cluster's points across from it, "
        "not of its centroid: a row of people seen at an angle is a metre deep (lower, desks and chairs seen at an angle "
        "gave false people)",
    )
    split_propagate_gap: float = field(
        0.35, description="a cut anchors the layers below only when its bodies lie this far apart across the line of "
        "sight (m): neighbours stand 0.35 m or more apart, a head and a raised hand or phone closer",
    )
    split_notch: bool = field(
        False,
        description="cut a too-wide cluster without two anchor groups at the deepest notch of its front (cuts chairs and "
        "desks of a real office into person-like parts: off)",
    )

    def __post_init__(self) -> None:
        if not self.threshold > 0:
            raise InputError(f"ClusteringConfig.threshold must be > 0, got {self.threshold}")
        if self.min_size < 1:
            raise InputError(f"ClusteringConfig.min_size must be >= 1, got {self.min_size}")
        if self.range_step < 0 or not self.range_link > 0:
            raise InputError(f"ClusteringConfig: need range_step >= 0 and range_link > 0, got {self.range_step}, {self.range_link}")
        if self.split_oblique_min_layer < 0:
            raise InputError(f"ClusteringConfig.split_oblique_min_layer must be >= 0, got {self.split_oblique_min_layer}")
        if self.split_propagate_min_layer < 0:
            raise InputError(f"ClusteringConfig.split_propagate_min_layer must be >= 0, got {self.split_propagate_min_layer}")
        if not self.split_propagate_gap >= 0:
            raise InputError(f"ClusteringConfig.split_propagate_gap must be >= 0, got {self.split_propagate_gap}")
        if self.split_width < 0 or not self.split_min_part > 0 or self.split_max_width < self.split_width:
            raise InputError(
                f"ClusteringConfig: need split_width >= 0, split_min_part > 0 and split_max_width >= split_width, got "
                f"{self.split_width}, {self.split_min_part}, {self.split_max_width}"
            )


def cluster_layers(
    points: np.ndarray,
    layers: np.ndarray,
    config: ClusteringConfig = ClusteringConfig(),
    *,
    pairs: NeighbourPairs | None = None,
    origin: np.ndarray | None = None,
    cells: np.ndarray | None = None,
    shell: NeighbourPairs | None = None,
    return_cut: bool = False,
) -> tuple[np.ndarray, int] | tuple[np.ndarray, int, np.ndarray]:
    """Cluster the points of each layer separately.

    Parameters
    ----------
    points : ndarray of shape (m, 3)
    layers : ndarray of shape (m,) int
        Layer of each point; points of different layers are never linked.
    pairs : NeighbourPairs, optional
        26-neighbour voxel pairs (:func:`lsn.voxel_grid.neighbour_pairs`); required by ``method="grid"``.
    origin : ndarray of shape (3,), optional
        Sensor position in the frame of ``points``; required when ``config.range_step > 0``.
    cells : ndarray of shape (m, 3) int64, optional
        Integer voxel cells (:class:`lsn.voxel_grid.Voxels`); required by ``range_step > 0`` with ``method="grid"``
        unless ``shell`` is given.
    shell : NeighbourPairs, optional
        :func:`lsn.voxel_grid.shell_pairs` of (at least) the far voxels (``range_step > 0``, ``method="grid"``),
        when the caller has them already (the detector shares them with the normals).

    Returns
    -------
    labels : ndarray of shape (m,) int64
        Cluster of each point, ``-1`` for points of too-small components. Clusters are
        numbered ``0 .. n_clusters-1`` by increasing layer, then by first point.
    n_clusters : int
    cut : ndarray of shape (n_clusters,) bool
        With ``return_cut``: the clusters that are parts of a too-wide one that :func:`split_wide` cut between bodies
        seen from above (the cuts that anchor the layers below).
    """
    p = np.asarray(points, dtype=np.float64)
    m = len(p)
    layers = np.asarray(layers, dtype=np.int64)
    if layers.shape != (m,):
        raise InputError(f"cluster_layers: layers must have shape ({m},), got {layers.shape}")
    if m == 0:
        return (np.zeros(0, dtype=np.int64), 0, np.zeros(0, dtype=bool)) if return_cut else (np.zeros(0, dtype=np.int64), 0)
    link = None
    if config.range_step > 0:
        if origin is None:
            raise InputError("cluster_layers: range_step > 0 needs the sensor origin")
        o = np.asarray(origin, dtype=np.float64)
        r2 = (p[:, 0] - o[0]) ** 2 + (p[:, 1] - o[1]) ** 2 + (p[:, 2] - o[2]) ** 2
        link = np.maximum(config.threshold, config.range_link * config.range_step * r2)  # per voxel
    if config.method == "radius":
        found = cKDTree(p).query_pairs(config.threshold, output_type="ndarray")
        i, j = found[:, 0], found[:, 1]
        if link is not None:
            fi, fj = _far_pairs_tree(p, link, config.threshold)
            i, j = np.concatenate([i, fi]), np.concatenate([j, fj])
    else:
        if pairs is None:
            raise InputError("clustering method 'grid' needs the voxel neighbour pairs")
        close = pairs.d2 <= config.threshold * config.threshold
        if link is not None:  # (link >= threshold: only the longer pairs need the far voxels' links)
            longer = np.flatnonzero(~close)
            lim = np.maximum(link[pairs.i[longer]], link[pairs.j[longer]])
            close[longer[pairs.d2[longer] <= lim * lim]] = True
        close &= layers[pairs.i] == layers[pairs.j]  # the layer test, on the same pass
        i, j = pairs.i[close], pairs.j[close]
        if link is not None:
            if shell is None and cells is None:
                raise InputError("cluster_layers: range_step > 0 with method 'grid' needs the voxel cells")
            fi, fj = _far_pairs_grid(p, cells, link, config.threshold, shell)
            same = layers[fi] == layers[fj]
            i, j = np.concatenate([i, fi[same]]), np.concatenate([j, fj[same]])
    if config.method == "radius":
        same = layers[i] == layers[j]
        i, j = i[same], j[same]
    # the link graph in CSR form directly (rows by a stable sort of i: the pairs come in a few sorted runs);
    # no duplicate summing or index sorting, which connected_components does not need
    indptr = np.zeros(m + 1, dtype=np.int64)
    np.cumsum(np.bincount(i, minlength=m), out=indptr[1:])
    graph = csr_matrix((np.ones(len(i)), j[stable_argsort(i, m)], indptr), shape=(m, m))
    _, comp = connected_components(graph, directed=True, connection="weak")  # = undirected components
    was_cut = None
    if config.split_width > 0 and origin is not None:
        comp, was_cut = split_wide(p, comp, np.asarray(origin, dtype=np.float64), config, layers=layers, return_cut=True)
    sizes = np.bincount(comp)
    big = sizes >= config.min_size
    # number the kept components by (layer, first point)
    first = stable_argsort(comp, len(sizes))[np.cumsum(sizes) - sizes]  # first point of each component (all are used)
    kept = np.flatnonzero(big)
    order = kept[np.lexsort((first[kept], layers[first[kept]]))]
    new = np.full(len(sizes), -1, dtype=np.int64)
    new[order] = np.arange(len(order))
    if not return_cut:
        return new[comp], len(order)
    cut = was_cut[order] if was_cut is not None else np.zeros(len(order), dtype=bool)
    return new[comp], len(order), cut


def split_wide(
    points: np.ndarray, comp: np.ndarray, origin: np.ndarray, config: ClusteringConfig, *, layers: np.ndarray | None = None,
    return_cut: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Cut the components too wide for one body where two bodies meet (people whose shoulders or arms touch).

    A component counts as too wide when its extent across the line of sight (horizontal, at right
    angles to the direction from its centroid to the sensor ``origin``) lies between
    ``config.split_width`` and ``split_max_width``. With ``config.split_notch`` (off by default: it also cut the
    chairs and desks of a real office into person-like parts), seen from above, bodies side by side are a row of
    arcs bulging towards the sensor: the cut goes through the deepest notch of the front profile
    (in 2 cm bins across the line of sight, the nearest point of each bin), or across an empty bin
    or a step in depth (one body behind the other), at least ``split_min_notch`` deep, leaving parts at
    least ``split_min_part`` wide and ``min_size`` points; each part is cut again while it is too wide.
    A flat front (a cupboard, a desk, a wall) has no such notch and stays whole.

    Before that, with ``config.split_anchors`` and the ``layers``, a too-wide component is cut between
    its *anchors*: the components of one or two layers above or below it, of ``min_size`` points and
    at most ``split_width`` wide, whose centroids lie inside it (within its extent across the line of
    sight, ``ANCHOR_DEPTH`` along it; from ``split_oblique_min_layer`` up, an anchor above may instead lie
    that close to the component's own points across from it: a row seen at an angle). Anchors less than
    ``split_anchor_gap`` apart across the line of sight (the legs, torso and head of one body) form one
    group; when the anchors of ``split_anchor_size`` points or more make two groups, a smaller one counts
    only that gap from every one of them, so that a hand or a sliver of a body between two bodies does
    not chain them into one (:func:`_anchor_groups`). The anchors above alone cut when they make more
    groups than all of them (a person's two legs chain a row of neighbours' legs). With two groups or
    more, every point goes to the group nearest across the line of sight (two people standing shoulder
    to shoulder whose hips-to-shoulders layers are one cluster, their legs and heads apart). A person's
    arms held out have the one body above and below them and stay whole.

    With ``config.split_propagate`` the components are cut top layer first, and the parts of a cut
    (at most ``split_width`` wide) become anchors of the layers below it, down to
    ``split_propagate_min_layer``, when every part had an anchor above it and the parts' bodies lie at
    least ``split_propagate_gap`` apart: heads cut the shoulders, those the chest, the chest the hips
    (a row of people touching in four layers, which the heads alone reach only two of).

    Parameters
    ----------
    points : ndarray of shape (m, 3)
    comp : ndarray of shape (m,) int
        Component of each point (0 .. k-1, every one used).
    origin : ndarray of shape (3,)
        The sensor position.
    layers : ndarray of shape (m,) int, optional
        Layer of each point (for the anchor cut).

    Returns
    -------
    ndarray of shape (m,) int64
        Components, the cut ones renumbered after the others (``k ..``).
    ndarray of bool
        With ``return_cut``: per component of the result, whether it is a part of a cut between bodies seen from
        above (those cuts alone anchor the layers below; a cut between a head and a hand is not one).
    """
    comp = np.asarray(comp, dtype=np.int64)
    k = int(comp.max()) + 1 if len(comp) else 0
    sizes = np.bincount(comp, minlength=k)
    cand = np.flatnonzero(sizes >= 2 * config.min_size)
    if len(cand) == 0:
        return (comp, np.zeros(k, dtype=bool)) if return_cut else comp
    # width of every component across its line of sight (one sort, reductions per run), a column at a time
    px, py = np.ascontiguousarray(points[:, 0]), np.ascontiguousarray(points[:, 1])
    mean = np.stack([np.bincount(comp, weights=w, minlength=k) / np.maximum(sizes, 1) for w in (px, py)], axis=1)
    u = origin[:2] - mean
    u /= np.maximum(np.hypot(u[:, 0], u[:, 1]), 1e-9)[:, None]
    ux, uy = u[:, 0][comp], u[:, 1][comp]
    rel_x, rel_y = px - mean[:, 0][comp], py - mean[:, 1][comp]
    across = rel_x * -uy + rel_y * ux
    order = stable_argsort(comp, k)
    ends = np.cumsum(sizes)
    starts = ends - sizes
    across_sorted = across[order]
    lo_s, hi_s = np.minimum.reduceat(across_sorted, starts), np.maximum.reduceat(across_sorted, starts)
    width = hi_s - lo_s
    wide = cand[(width[cand] > config.split_width) & (width[cand] <= config.split_max_width)]
    if len(wide) == 0:
        return (comp, np.zeros(k, dtype=bool)) if return_cut else comp
    out = comp.copy()
    anchors = None
    hopeful = np.zeros(len(wide), dtype=bool)  # at least two anchors inside (what _anchor_cut looks at first)
    if config.split_anchors and layers is not None:
        comp_layer = np.zeros(k, dtype=np.int64)
        comp_layer[comp] = layers
        anchors = np.flatnonzero((sizes >= config.min_size) & (width <= config.split_width))
        if len(anchors):
            # _anchor_cut's first two tests for all the wide components at once (the same arithmetic)
            dl = np.abs(comp_layer[anchors][None, :] - comp_layer[wide][:, None])
            dx = mean[anchors, 0][None, :] - mean[wide, 0][:, None]
            dy = mean[anchors, 1][None, :] - mean[wide, 1][:, None]
            uw = u[wide]
            a_s = dx * -uw[:, 1:2] + dy * uw[:, 0:1]
            a_t = dx * uw[:, 0:1] + dy * uw[:, 1:2]
            near = (dl >= 1) & (dl <= 2) & (a_s >= lo_s[wide, None]) & (a_s <= hi_s[wide, None])
            inside = near & (np.abs(a_t) <= ANCHOR_DEPTH)
            hopeful = np.count_nonzero(inside, axis=1) >= 2
            # from split_oblique_min_layer up, anchors above also count at the depth of the cluster's points: a
            # superset of _anchor_cut's test (the cluster's whole depth), looked at only where it can matter
            up = near & (comp_layer[anchors][None, :] > comp_layer[wide][:, None]) & ~inside
            maybe = ~hopeful & (comp_layer[wide] >= config.split_oblique_min_layer) & up.any(axis=1)
            for q in np.flatnonzero(maybe):
                t = _toward(rel_x, rel_y, order[starts[wide[q]] : ends[wide[q]]], u[wide[q]])
                deep = up[q] & (a_t[q] >= t.min() - ANCHOR_DEPTH) & (a_t[q] <= t.max() + ANCHOR_DEPTH)
                hopeful[q] = np.count_nonzero(inside[q] | deep) >= 2
    if anchors is not None and config.split_propagate:
        # top layer first: the parts of a cut are anchors of the layers below it (a row of people whose
        # hips-to-shoulders layers are one cluster each: the heads cut the shoulders, those the chest, ...)
        down = np.argsort(-comp_layer[wide], kind="stable")
        wide, hopeful = wide[down], hopeful[down]
    added = 0  # anchors added by cuts so far (their hopeful test is _anchor_cut's own)
    n_own = 0 if anchors is None else len(anchors)  # the anchors of the clustering itself come first
    cut_ids: list[int] = []
    for c, hope in zip(wide.tolist(), hopeful.tolist()):
        low = anchors is not None and comp_layer[c] < config.split_propagate_min_layer
        more = added and not low
        if not (hope or more or config.split_notch):
            continue
        idx = order[starts[c] : ends[c]]
        s = across[idx]
        t = _toward(rel_x, rel_y, idx, u[c])
        use = anchors[:n_own] if low else anchors
        cut = _anchor_cut(s, t, mean, sizes, use, comp_layer, c, u[c], config) if (hope or more) else None
        if cut is None:
            if not config.split_notch:
                continue
            parts, from_above = _cut(s, t, config), False
        else:
            parts, from_above = cut
        ids = [c]
        for part in parts[1:]:
            out[idx[part]] = k
            ids.append(k)
            k += 1
        if len(parts) > 1 and from_above:
            cut_ids += ids
        if anchors is None or not config.split_propagate or len(parts) < 2 or not from_above:
            continue  # (a cut between a head above and a hand on the hip below must not cut the layers under it)
        new = [(q, part) for q, part in zip(ids, parts) if np.ptp(s[part]) <= config.split_width]
        if not new:
            continue
        grow = k - len(sizes)
        if grow > 0:  # room for the new components' rows
            mean = np.concatenate([mean, np.zeros((grow, 2))])
            sizes = np.concatenate([sizes, np.zeros(grow, dtype=sizes.dtype)])
            comp_layer = np.concatenate([comp_layer, np.full(grow, comp_layer[c])])
        for q, part in new:
            pts = idx[part]
            mean[q] = px[pts].mean(), py[pts].mean()
            sizes[q] = len(pts)
        anchors = np.concatenate([anchors, [q for q, _ in new]])
        added += len(new)
    if not return_cut:
        return out
    was_cut = np.zeros(k, dtype=bool)
    was_cut[cut_ids] = True
    return out, was_cut


def _toward(rel_x: np.ndarray, rel_y: np.ndarray, idx: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Points ``idx`` along the line of sight of their component (unit ``u``, towards the sensor), from its centroid."""
    return rel_x[idx] * u[0] + rel_y[idx] * u[1]


def _anchor_cut(
    s: np.ndarray, t: np.ndarray, mean: np.ndarray, sizes: np.ndarray, anchors: np.ndarray, comp_layer: np.ndarray,
    c: int, u: np.ndarray, config: ClusteringConfig,
) -> tuple[list[np.ndarray], bool] | None:
    """Parts of component ``c`` (``s``, ``t``: its points across and along the line of sight) by its anchor groups, and whether the cut
    may anchor the layers below: every group holds an anchor above it (a body seen from its head down) and the groups
    lie at least ``split_propagate_gap`` apart; None: fewer than two groups."""
    dl = np.abs(comp_layer[anchors] - comp_layer[c])
    a = anchors[(dl >= 1) & (dl <= 2)]
    if len(a) < 2:
        return None
    d = mean[a] - mean[c]
    a_s = d[:, 0] * -u[1] + d[:, 1] * u[0]  # across, as s
    a_t = d[:, 0] * u[0] + d[:, 1] * u[1]
    up = comp_layer[a] > comp_layer[c]  # the anchors above
    inside = (a_s >= s.min()) & (a_s <= s.max()) & (np.abs(a_t) <= ANCHOR_DEPTH)
    if comp_layer[c] >= config.split_oblique_min_layer:
        # an anchor above also lies inside within ANCHOR_DEPTH along the line of sight of the cluster's own points
        # across from it (5 cm either side): a row seen at an angle is a metre deep, each body at its own depth
        by_s = np.argsort(s, kind="stable")
        ss, cum = s[by_s], np.concatenate([[0.0], np.cumsum(t[by_s])])
        lo, hi = np.searchsorted(ss, a_s - 0.05), np.searchsorted(ss, a_s + 0.05, side="right")
        local = (cum[hi] - cum[lo]) / np.maximum(hi - lo, 1)
        inside |= (a_s >= ss[0]) & (a_s <= ss[-1]) & (hi > lo) & (np.abs(a_t - local) <= ANCHOR_DEPTH) & up
    a, a_s, up = a[inside], a_s[inside], up[inside]
    if len(a) < 2:
        return None
    order = np.argsort(a_s)
    a, a_s, up = a[order], a_s[order], up[order]
    # all the anchors, or those above alone when they tell more bodies apart: a person's two legs are as far
    # apart as two neighbours' near legs and chain a row into one group; the heads and the parts already cut
    # above do not (the legs alone are no set of their own: one body's two legs would cut its held-out arms)
    best, n_groups = None, 0
    for sel in (np.ones(len(a), dtype=bool), up):
        got = _anchor_groups(a_s[sel], sizes[a[sel]], config)
        if got is not None and int(got[1][-1]) + 1 > n_groups:  # (groups are numbered 0 .. n - 1 in order)
            keep, group = got
            best, n_groups = (a[sel][keep], a_s[sel][keep], up[sel][keep], group), int(group[-1]) + 1
    if best is None:
        return None
    a, a_s, up, group = best
    w = sizes[a].astype(np.float64)
    centre = np.bincount(group, weights=w * a_s) / np.bincount(group, weights=w)
    bounds = (centre[1:] + centre[:-1]) / 2  # cut midway between neighbouring groups
    part = np.searchsorted(bounds, s)
    parts = [np.flatnonzero(part == g) for g in range(n_groups)]
    if min(len(q) for q in parts) < config.min_size:
        return None
    held = np.bincount(group, weights=up.astype(np.float64), minlength=n_groups)  # anchors above, per group
    apart = bool(np.all(np.diff(centre) >= config.split_propagate_gap))
    return parts, bool(np.all(held > 0)) and apart


def _anchor_groups(a_s: np.ndarray, size: np.ndarray, config: ClusteringConfig) -> tuple[np.ndarray, np.ndarray] | None:
    """The anchors that count (indices into ``a_s``, sorted across) and their body groups; None: fewer than two groups.

    Anchors less than ``split_anchor_gap`` apart across the line of sight are one body. When the anchors
    of ``split_anchor_size`` points or more make two groups, a smaller anchor counts only at least that
    gap from every one of them: a hand or a sliver between two bodies cannot chain them into one, and a
    far or half-hidden head beside them still adds its body.
    """
    keep = np.arange(len(a_s))
    big = size >= config.split_anchor_size
    if config.split_anchor_size > 0 and (np.diff(a_s[big]) >= config.split_anchor_gap).any():
        far = np.min(np.abs(a_s[:, None] - a_s[big][None, :]), axis=1) >= config.split_anchor_gap
        keep = np.flatnonzero(big | far)
    group = np.concatenate([[0], np.cumsum(np.diff(a_s[keep]) >= config.split_anchor_gap)])
    if len(keep) < 2 or group[-1] < 1:
        return None
    return keep, group


def _cut(s: np.ndarray, t: np.ndarray, config: ClusteringConfig, step: float = 0.02) -> list[np.ndarray]:
    """Indices of the parts of one too-wide component (``s`` across, ``t`` towards the sensor), widest first cut."""
    lo, hi = float(s.min()), float(s.max())
    if hi - lo <= config.split_width:
        return [np.arange(len(s))]
    nb = int(np.ceil((hi - lo) / step)) + 1
    b = np.minimum(((s - lo) / step).astype(np.int64), nb - 1)
    count = np.bincount(b, minlength=nb)
    front = np.full(nb, -np.inf)  # nearest point of each bin: a sort and a reduceat, not the slow maximum.at
    by_bin = np.argsort(b, kind="stable")
    used = np.flatnonzero(count)
    front[used] = np.maximum.reduceat(t[by_bin], np.cumsum(count)[used] - count[used])
    first, last = int(np.ceil(config.split_min_part / step)), nb - 1 - int(np.ceil(config.split_min_part / step))
    if last < first:
        return [np.arange(len(s))]
    filled = np.where(np.isfinite(front), front, np.nan)
    # fill empty bins from the left for the running maxima (an empty bin is itself the best cut)
    left_max = np.fmax.accumulate(filled)
    right_max = np.fmax.accumulate(filled[::-1])[::-1]
    f = np.where(np.isfinite(front), front, -1e3)
    notch = np.minimum(left_max, right_max) - f  # how far the front recedes here behind both sides
    jump = np.zeros(nb)
    jump[1:] = np.abs(np.diff(np.nan_to_num(filled, nan=-1e3)))
    score = np.maximum(notch, jump) - 1e-4 * count  # ties: the sparser bin
    c = first + int(np.argmax(score[first : last + 1]))
    if score[c] < config.split_min_notch:
        return [np.arange(len(s))]  # a flat front (a cupboard, a desk): no two bodies to part
    cut = lo + c * step
    left = np.flatnonzero(s < cut)
    right = np.flatnonzero(s >= cut)
    if min(len(left), len(right)) < config.min_size:
        return [np.arange(len(s))]
    parts = []
    for side in (left, right):
        parts += [side[q] for q in _cut(s[side], t[side], config, step)]
    return parts


def _far_pairs_tree(p: np.ndarray, link: np.ndarray, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of far voxels (``link > threshold``) within the larger of their two links (KD-tree)."""
    far = np.flatnonzero(link > threshold)
    if len(far) < 2:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    found = cKDTree(p[far]).query_pairs(float(link[far].max()), output_type="ndarray")
    return _within_link(p, far[found[:, 0]], far[found[:, 1]], link)


def _within_link(p: np.ndarray, i: np.ndarray, j: np.ndarray, link: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i, j) at most the larger of their two links apart."""
    d = p[i] - p[j]
    lim = np.maximum(link[i], link[j])
    ok = d[:, 0] ** 2 + d[:, 1] ** 2 + d[:, 2] ** 2 <= lim * lim
    return i[ok], j[ok]


def _far_pairs_grid(
    p: np.ndarray, cells: np.ndarray | None, link: np.ndarray, threshold: float, shell: NeighbourPairs | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Pairs of a far voxel (``link > threshold``) and a voxel two cells away within the link.

    The 98 cells of the 5x5x5 shell around each far voxel (:func:`lsn.voxel_grid.shell_pairs`, or the
    given ``shell`` pairs of a superset of the far voxels); with the 26-neighbour pairs this covers
    links up to two cells (6 cm of 3 cm voxels beyond the 26 neighbours; a Kinect v1's depth planes
    are 6 cm apart at 4.6 m, 7 cm at 5 m).
    """
    is_far = link > threshold
    if shell is None:
        shell = shell_pairs(p, np.asarray(cells, dtype=np.int64), is_far)
    # within the larger link of the two ends; a superset's pairs of two near voxels are left out, as the
    # 26-neighbour grid leaves out every pair two cells apart
    lim = np.maximum(link[shell.i], link[shell.j])
    ok = (shell.d2 <= lim * lim) & (is_far[shell.i] | is_far[shell.j])
    return shell.i[ok], shell.j[ok]
