"""Clustering per layer: 10 cm apart stays two at 6 cm; layers never join; small ones dropped."""

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.rgbd.clustering import ClusteringConfig, cluster_layers
from lsn.voxel_grid import VoxelGrid


def _patch(x0: float, z0: float, n: int = 6, step: float = 0.03) -> np.ndarray:
    g = np.arange(n) * step
    return np.stack(np.meshgrid(x0 + g, [0.0], z0 + g[:4], indexing="ij"), -1).reshape(-1, 3) + 0.015


@pytest.mark.parametrize("method", ["radius", "grid"])
def test_two_patches_10cm_apart_stay_two(method):
    a = _patch(0.0, 0.0)
    b = _patch(a[:, 0].max() + 0.10 - 0.015, 0.0)  # 10 cm gap between the nearest points
    c = _patch(0.0, 0.3)[:3]  # 3 points in another layer: too small
    pts = np.concatenate([a, b, c])
    grid = VoxelGrid()
    vox = grid(pts)
    layers = (vox.centroids[:, 2] >= 0.25).astype(int)
    labels, n = cluster_layers(vox.centroids, layers, ClusteringConfig(0.06, min_size=5, method=method), pairs=grid.pairs(vox))
    assert n == 2
    lab_pts = labels[vox.inverse]
    assert len(set(lab_pts[: len(a)])) == 1 and len(set(lab_pts[len(a) : len(a) + len(b)])) == 1
    assert lab_pts[0] != lab_pts[len(a)]
    assert np.all(lab_pts[len(a) + len(b) :] == -1)


def test_layers_are_never_joined():
    pts = np.array([[0.0, 0, 0.24], [0.0, 0, 0.26], [0.01, 0, 0.24], [0.01, 0, 0.26]])
    labels, n = cluster_layers(pts, np.array([0, 1, 0, 1]), ClusteringConfig(0.06, min_size=1))
    assert n == 2
    assert labels[0] == labels[2] != labels[1] == labels[3]


def _quantised_torso(distance: float, y0: float = 0.0, radius: float = 0.16) -> np.ndarray:
    """The sensor-facing half of a 20 cm tall cylinder ``distance`` m away along x, its depth
    rounded to a Kinect v1's disparity steps there (6 cm at 4.6 m: planes 2 voxels apart)."""
    from lsn.rgbd.config import KINECT_V1_DEPTH_STEP

    a, z = np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 60), np.arange(0.03, 0.23, 0.01))
    x = distance - radius * np.cos(a)
    step = KINECT_V1_DEPTH_STEP * distance**2
    x = np.round(x / step) * step
    return np.stack([x, y0 + radius * np.sin(a), z], -1).reshape(-1, 3)


@pytest.mark.parametrize(("method", "distance"), [("radius", 4.6), ("grid", 4.4)])
def test_far_depth_planes_join_with_range_step(method, distance):
    """Far away a fixed 6 cm link cuts one quantised torso into slivers (the grid links of 26
    neighbours already at 4.4 m, exact radius links at 4.6 m); the range step joins it, and keeps
    two torsos 30 cm apart two; at 2 m both settings give one cluster."""
    from lsn.rgbd.config import KINECT_V1_DEPTH_STEP

    grid = VoxelGrid()
    origin = np.zeros(3)
    fixed = ClusteringConfig(0.06, min_size=3, method=method)
    adaptive = ClusteringConfig(0.06, min_size=3, method=method, range_step=KINECT_V1_DEPTH_STEP)
    far = grid(_quantised_torso(distance))
    layers = np.zeros(len(far.centroids), dtype=int)
    _, n_fixed = cluster_layers(far.centroids, layers, fixed, pairs=grid.pairs(far))
    _, n_adaptive = cluster_layers(far.centroids, layers, adaptive, pairs=grid.pairs(far), origin=origin, cells=far.cells)
    assert n_fixed >= 3 and n_adaptive == 1
    two = grid(np.concatenate([_quantised_torso(distance), _quantised_torso(distance, y0=0.62)]))  # 30 cm between the surfaces
    labels, n_two = cluster_layers(two.centroids, np.zeros(len(two.centroids), dtype=int), adaptive,
                                   pairs=grid.pairs(two), origin=origin, cells=two.cells)
    assert n_two == 2
    near = grid(_quantised_torso(2.0))
    nl = np.zeros(len(near.centroids), dtype=int)
    assert cluster_layers(near.centroids, nl, fixed, pairs=grid.pairs(near))[1] == 1
    assert cluster_layers(near.centroids, nl, adaptive, pairs=grid.pairs(near), origin=origin, cells=near.cells)[1] == 1


def test_range_step_needs_the_sensor_origin():
    with pytest.raises(ValueError, match="origin"):
        cluster_layers(np.zeros((2, 3)), np.zeros(2, dtype=int), ClusteringConfig(range_step=0.003))


def _torso_arcs(centres_y: list[float], x: float = 3.0, half_width: float = 0.24, depth: float = 0.12) -> np.ndarray:
    """Top-view fronts of torsos side by side (facing a sensor at the origin along +x), one 25 cm layer, voxel-spaced.

    Each front is a half ellipse bulging towards the sensor; neighbours whose hips are closer than
    twice ``half_width`` overlap, so the layer's points form one connected component.
    """
    pts = []
    for cy in centres_y:
        y = np.arange(-half_width, half_width + 1e-9, 0.02)
        xf = x - depth * np.sqrt(np.clip(1 - (y / half_width) ** 2, 0, 1))
        for z in np.arange(1.0, 1.25, 0.03):
            pts.append(np.stack([xf, cy + y, np.full_like(y, z)], axis=1))
    return np.concatenate(pts)


@pytest.mark.parametrize("gap", [0.42, 0.47])
def test_touching_torsos_are_cut_between_the_bodies(gap):
    pts = _torso_arcs([-gap / 2, gap / 2])
    layers = np.zeros(len(pts), dtype=int)
    origin = np.array([0.0, 0.0, 1.2])
    one, n_one = cluster_layers(pts, layers, ClusteringConfig(0.06, min_size=10, split_width=0.0), origin=origin)
    assert n_one == 1  # the two fronts touch: one cluster 0.9 m wide
    cfg = ClusteringConfig(0.06, min_size=10, split_width=0.7, split_notch=True)
    labels, n = cluster_layers(pts, layers, cfg, origin=origin)
    assert n == 2
    # every point goes to the body on its side of the midline, but for the 4 cm where the fronts meet
    side = pts[:, 1] > 0
    clear = np.abs(pts[:, 1]) > 0.04
    assert len(set(labels[side & clear])) == 1 and len(set(labels[~side & clear])) == 1
    assert labels[side & clear][0] != labels[~side & clear][0]


def test_three_touching_torsos_are_three_and_narrow_or_very_wide_clusters_stay_whole():
    origin = np.array([0.0, 0.0, 1.2])
    layers3 = np.zeros(len(_torso_arcs([-0.45, 0.0, 0.45])), dtype=int)
    cfg = ClusteringConfig(0.06, min_size=10, split_width=0.7, split_notch=True)
    _, n3 = cluster_layers(_torso_arcs([-0.45, 0.0, 0.45]), layers3, cfg, origin=origin)
    assert n3 == 3
    one = _torso_arcs([0.0])  # one body, 0.48 m wide: not cut
    _, n1 = cluster_layers(one, np.zeros(len(one), dtype=int), cfg, origin=origin)
    assert n1 == 1
    # a wall 3 m wide (beyond split_max_width) is not cut into person-wide pieces
    y = np.arange(-1.5, 1.5, 0.02)
    wall = np.concatenate([np.stack([np.full_like(y, 4.0), y, np.full_like(y, z)], axis=1) for z in np.arange(1.0, 1.25, 0.03)])
    _, nw = cluster_layers(wall, np.zeros(len(wall), dtype=int), cfg, origin=origin)
    assert nw == 1
    with pytest.raises(InputError, match="split"):
        ClusteringConfig(split_width=0.9, split_max_width=0.5)


def _flat_front(y0: float, y1: float, x: float, z0: float, z1: float) -> np.ndarray:
    """A flat vertical strip facing a sensor at the origin (no notch anywhere), voxel-spaced."""
    y = np.arange(y0, y1 + 1e-9, 0.02)
    return np.concatenate([np.stack([np.full_like(y, x), y, np.full_like(y, z)], axis=1) for z in np.arange(z0, z1, 0.03)])


def _parted(labels: np.ndarray, at: np.ndarray, y: np.ndarray, gap: float = 0.02) -> bool:
    """Whether the points ``at`` below ``-gap`` and those above ``+gap`` in ``y`` lie each in one cluster, two different ones."""
    left, right = set(labels[at & (y < -gap)]), set(labels[at & (y > gap)])
    return len(left) == 1 and len(right) == 1 and left != right


def test_a_flat_wide_layer_is_cut_between_the_two_bodies_above_and_below_it():
    # two bodies 0.45 m apart: legs (layer 0) and heads (layer 2) apart, one flat 0.8 m front in layer 1
    origin = np.array([0.0, 0.0, 1.2])
    parts = [_flat_front(-0.36, -0.1, 3.0, 0.05, 0.25), _flat_front(0.1, 0.36, 3.0, 0.05, 0.25),
             _flat_front(-0.4, 0.4, 3.0, 0.3, 0.5),
             _flat_front(-0.32, -0.14, 3.0, 0.55, 0.75), _flat_front(0.14, 0.32, 3.0, 0.55, 0.75)]
    pts = np.concatenate(parts)
    layers = np.concatenate([np.full(len(q), k) for k, q in zip([0, 0, 1, 2, 2], parts)])
    mid = layers == 1
    no_anchor = ClusteringConfig(0.06, min_size=10, split_width=0.55, split_anchors=False)
    labels, _ = cluster_layers(pts, layers, no_anchor, origin=origin)
    assert len(set(labels[mid])) == 1  # a flat front has no notch to cut at
    labels, n = cluster_layers(pts, layers, ClusteringConfig(0.06, min_size=10, split_width=0.55), origin=origin)
    assert n == 6 and len(set(labels[mid])) == 2
    assert _parted(labels, mid, pts[:, 1])  # cut at the midline between the bodies


def test_a_hand_between_the_two_bodies_does_not_chain_their_anchors():
    # the two bodies of the test above without their heads (above the frame), and a hand (16 voxels) between their
    # legs at y = 0: anchors at -0.23, 0 and +0.23 m are each less than split_anchor_gap (0.25 m) from the next,
    # one group, so the wide layer stayed whole; an anchor now needs split_anchor_size (30) voxels and the hand is none
    origin = np.array([0.0, 0.0, 1.2])
    parts = [_flat_front(-0.36, -0.1, 3.0, 0.05, 0.25), _flat_front(0.1, 0.36, 3.0, 0.05, 0.25),
             _flat_front(-0.03, 0.03, 2.9, 0.1, 0.2),
             _flat_front(-0.4, 0.4, 3.0, 0.3, 0.5)]
    assert len(parts[2]) == 16
    pts = np.concatenate(parts)
    layers = np.concatenate([np.full(len(q), k) for k, q in zip([0, 0, 0, 1], parts)])
    mid = layers == 1
    labels, _ = cluster_layers(pts, layers, ClusteringConfig(0.06, min_size=10, split_width=0.55), origin=origin)
    assert _parted(labels, mid, pts[:, 1])
    every = ClusteringConfig(0.06, min_size=10, split_width=0.55, split_anchor_size=0)
    labels, _ = cluster_layers(pts, layers, every, origin=origin)
    assert len(set(labels[mid])) == 1  # the rule of before
    # with the heads in view, the anchors above alone (the two heads) cut it whatever the size rule
    heads = [_flat_front(-0.32, -0.14, 3.0, 0.55, 0.75), _flat_front(0.14, 0.32, 3.0, 0.55, 0.75)]
    pts2 = np.concatenate([pts, *heads])
    layers2 = np.concatenate([layers, np.full(sum(len(h) for h in heads), 2)])
    labels, _ = cluster_layers(pts2, layers2, every, origin=origin)
    assert len(set(labels[layers2 == 1])) == 2


def test_a_wide_layer_over_one_body_stays_whole():
    # arms held out: a 0.8 m layer with one body (legs 0.2 m apart, one head) above and below
    origin = np.array([0.0, 0.0, 1.2])
    parts = [_flat_front(-0.2, -0.08, 3.0, 0.05, 0.25), _flat_front(0.08, 0.2, 3.0, 0.05, 0.25),
             _flat_front(-0.4, 0.4, 3.0, 0.3, 0.5), _flat_front(-0.1, 0.1, 3.0, 0.55, 0.75)]
    pts = np.concatenate(parts)
    layers = np.concatenate([np.full(len(q), k) for k, q in zip([0, 0, 1, 2], parts)])
    labels, n = cluster_layers(pts, layers, ClusteringConfig(0.06, min_size=10, split_width=0.55), origin=origin)
    assert n == 4 and len(set(labels[layers == 1])) == 1


def _row_of_three(head_z: tuple[float, float, float] = (1.55, 1.55, 1.55)) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Three bodies 0.45 m apart facing a sensor 3 m away: two legs each in layers 0 and 1 (0.2 m apart, so a leg
    is as near its neighbour's leg as its own), one flat front across all three from hips to shoulders
    (layers 2-5) and a head each in layer 6, its bottom at ``head_z`` (the higher, the smaller)."""
    centres = [-0.45, 0.0, 0.45]
    parts, layers = [], []
    for c in centres:
        for leg in (-0.1, 0.1):
            for k in (0, 1):
                parts.append(_flat_front(c + leg - 0.04, c + leg + 0.04, 3.0, 0.25 * k + 0.05, 0.25 * k + 0.25))
                layers.append(k)
    for k in range(2, 6):
        parts.append(_flat_front(-0.67, 0.67, 3.0, 0.25 * k + 0.05, 0.25 * k + 0.25))
        layers.append(k)
    for c, z in zip(centres, head_z):
        parts.append(_flat_front(c - 0.08, c + 0.08, 3.0, z, 1.75))
        layers.append(6)
    pts = np.concatenate(parts)
    return pts, np.concatenate([np.full(len(q), k) for k, q in zip(layers, parts)]), centres


def _bodies_of_each_layer(pts, layers, labels, centres, wide_layers=range(2, 6)):
    """For each wide layer, the number of clusters and whether each body's middle third lies in its own cluster."""
    out = []
    for k in wide_layers:
        at = layers == k
        own = [set(labels[at & (np.abs(pts[:, 1] - c) < 0.07)]) for c in centres]
        out.append((len(set(labels[at])), all(len(o) == 1 for o in own) and len(set().union(*own)) == len(centres)))
    return out


def test_a_row_touching_from_hips_to_shoulders_is_cut_from_the_heads_down():
    # four wide layers between legs and heads: the heads anchor only the two top ones, and legs (a person's two
    # as far apart as neighbours') chain the row into one group; the parts of each cut anchor the layers below
    origin = np.array([0.0, 0.0, 1.2])
    pts, layers, centres = _row_of_three()
    config = ClusteringConfig(0.06, min_size=10, split_width=0.55)
    labels, _ = cluster_layers(pts, layers, config, origin=origin)
    assert _bodies_of_each_layer(pts, layers, labels, centres) == [(3, True)] * 4
    before = ClusteringConfig(0.06, min_size=10, split_width=0.55, split_propagate=False)
    labels, _ = cluster_layers(pts, layers, before, origin=origin)
    assert _bodies_of_each_layer(pts, layers, labels, centres)[:2] == [(1, False)] * 2  # hips and waist stayed one


def test_a_small_head_between_large_ones_still_counts():
    # the middle head shows only its top (below split_anchor_size): it lies a body gap from both large heads, so it
    # is a body of its own and the shoulders are cut in three, not two
    origin = np.array([0.0, 0.0, 1.2])
    pts, layers, centres = _row_of_three(head_z=(1.55, 1.7, 1.55))
    assert 10 <= np.count_nonzero((layers == 6) & (np.abs(pts[:, 1]) < 0.1)) < 30
    labels, _ = cluster_layers(pts, layers, ClusteringConfig(0.06, min_size=10, split_width=0.55), origin=origin)
    assert _bodies_of_each_layer(pts, layers, labels, centres, wide_layers=[5]) == [(3, True)]


def test_a_cut_between_a_head_and_a_hand_on_the_hip_does_not_cut_the_body_under_it():
    # one body 0.6 m wide (arms) from hips to shoulders (layers 1-4), its head above (layer 5) and a hand held
    # 0.15 m in front of the hip (layer 3, 0.27 m to the side): the shoulders' layer has the head above and the hand
    # below, two groups, and is cut as before; that cut has no anchor above the hand, so it anchors nothing below it
    origin = np.array([0.0, 0.0, 1.2])
    parts = [_flat_front(-0.3, 0.3, 3.0, 0.25 * k + 0.05, 0.25 * k + 0.25) for k in range(1, 5)]
    parts += [_flat_front(-0.08, 0.08, 3.0, 1.3, 1.5), _flat_front(0.25, 0.29, 2.85, 0.8, 1.0)]
    pts = np.concatenate(parts)
    layers = np.concatenate([np.full(len(q), k) for k, q in zip([1, 2, 3, 4, 5, 3], parts)])
    torso = pts[:, 0] > 2.95
    for config in (ClusteringConfig(0.06, min_size=10, split_width=0.55),
                   ClusteringConfig(0.06, min_size=10, split_width=0.55, split_propagate=False)):
        labels, _ = cluster_layers(pts, layers, config, origin=origin)
        assert len(set(labels[torso & (layers == 4)])) == 2  # the shoulders: cut between head and hand
        assert [len(set(labels[torso & (layers == k)])) for k in (1, 2, 3)] == [1, 1, 1]


def test_a_row_seen_at_an_angle_is_cut_by_the_heads_at_their_own_depth():
    # two bodies side by side seen at an angle: the near one 3.0 m away, the other 3.7 m, their chests one diagonal
    # cluster (layer 4); each head (layer 5) lies 0.36 m along the line of sight from that cluster's centroid, too far
    # for the centroid test, but on the cluster's own points across from it
    origin = np.array([0.0, 0.0, 1.2])
    y = np.arange(-0.45, 0.45 + 1e-9, 0.02)
    x = 2.7 + (y + 0.45) * (1.3 / 0.9)
    chest = np.concatenate([np.stack([x, y, np.full_like(y, z)], axis=1) for z in np.arange(1.1, 1.25, 0.03)])
    heads = [_flat_front(c - 0.08, c + 0.08, 2.7 + (c + 0.45) * (1.3 / 0.9), 1.35, 1.5) for c in (-0.25, 0.25)]
    pts = np.concatenate([chest, *heads])
    layers = np.concatenate([np.full(len(chest), 4), np.full(sum(len(h) for h in heads), 5)])
    at = layers == 4
    labels, _ = cluster_layers(pts, layers, ClusteringConfig(0.06, min_size=10, split_width=0.55), origin=origin)
    assert _parted(labels, at, pts[:, 1], gap=0.1)
    centroid_only = ClusteringConfig(0.06, min_size=10, split_width=0.55, split_oblique_min_layer=5)
    labels, _ = cluster_layers(pts, layers, centroid_only, origin=origin)
    assert len(set(labels[at])) == 1
