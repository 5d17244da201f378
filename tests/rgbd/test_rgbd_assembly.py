"""Assembly: a vertical chain is one person; two chains 0.4 m apart are two (chain rule)."""

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.rgbd.assembly import AssemblyConfig, assemble, hidden_sides


def _chain(x: float, y: float, n: int = 6, sh: float = 0.25) -> tuple[np.ndarray, np.ndarray]:
    z = (np.arange(n) + 0.5) * sh
    return np.c_[np.full(n, x), np.full(n, y), z], np.arange(n)


def test_one_chain_of_six_is_one_person_under_both_rules():
    c, layers = _chain(2.0, 0.0)
    for rule in ("paper", "chain"):
        people = assemble(c, layers, 0.25, AssemblyConfig(rule=rule))
        assert len(people) == 1 and len(people[0]) == 6


def test_two_chains_04m_apart_merge_under_paper_rule_not_chain_rule():
    a, la = _chain(2.0, 0.0)
    b, lb = _chain(2.0, 0.4)
    c = np.concatenate([a, b])
    layers = np.concatenate([la, lb])
    paper = assemble(c, layers, 0.25, AssemblyConfig(rule="paper"))
    chain = assemble(c, layers, 0.25, AssemblyConfig(rule="chain"))
    assert len(chain) == 2
    assert sorted(map(len, chain)) == [6, 6]
    # the paper links any two centres within 2 x 0.25 m: with centres 0.4 m apart, 2-NN links cross
    # over and the pair becomes one person
    assert len(paper) == 1


def test_two_clusters_are_not_a_person_and_a_skipped_layer_is_bridged():
    c, layers = _chain(1.0, 0.0, n=2)
    assert assemble(c, layers, 0.25, AssemblyConfig()) == []
    c, layers = _chain(1.0, 0.0, n=5)
    keep = layers != 2  # one misclassified layer in the middle
    people = assemble(c[keep], layers[keep], 0.25, AssemblyConfig(rule="chain", max_layer_gap=2))
    assert len(people) == 1 and len(people[0]) == 4


def test_attach_joins_the_other_half_of_a_split_layer_but_never_a_neighbour():
    c, layers = _chain(2.0, 0.0, n=2)  # a chain of two (too short) ...
    half = np.array([[2.0, 0.15, c[0, 2]]])  # ... plus the other half of its lowest layer, 15 cm aside
    other = _chain(2.0, 0.45, n=2)[0]  # a second short chain 0.45 m away
    pts = np.concatenate([c, half, other])
    lay = np.array([0, 1, 0, 0, 1])
    assert assemble(pts, lay, 0.25, AssemblyConfig(attach_distance=0.0)) == []
    people = assemble(pts, lay, 0.25, AssemblyConfig(attach_distance=0.2))
    assert len(people) == 1 and sorted(people[0].tolist()) == [0, 1, 2]


def test_a_chain_skipping_two_layers_is_not_a_person():
    z = (np.array([0, 2, 4, 5]) + 0.5) * 0.25  # layers 0, 2, 4, 5: two layers missing (a desk edge, a pole)
    c = np.c_[np.full(4, 2.0), np.zeros(4), z]
    layers = np.array([0, 2, 4, 5])
    assert assemble(c, layers, 0.25, AssemblyConfig(max_missing_layers=1)) == []
    assert len(assemble(c, layers, 0.25, AssemblyConfig(max_missing_layers=2))) == 1


def test_bridging_crosses_layers_where_the_body_merged_with_a_neighbour():
    # a person's layers 1-2 and 5-6 are person clusters; layers 3-4 merged with the person beside
    # them into one wide cluster (not a person part) that lies over this person's floor position
    z = (np.array([1, 2, 5, 6]) + 0.5) * 0.25
    c = np.c_[np.full(4, 2.0), np.zeros(4), z]
    layers = np.array([1, 2, 5, 6])
    cover = np.zeros((4, 7), dtype=bool)
    cover[:, [3, 4]] = True
    assert assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=0), cover) == []
    assert assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=2)) == []  # nothing covers: no bridge
    people = assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=2), cover)
    assert len(people) == 1 and people[0].tolist() == [0, 1, 2, 3]
    # the link 2 -> 5 spans 3 layers: max_layer_gap (2) plus one bridged layer
    assert len(assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=1), cover)) == 1
    assert assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=1, max_layer_gap=1), cover) == []
    # with neither layer covered the gap is two missing layers: no person
    open_ = np.zeros((4, 7), dtype=bool)
    assert assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=2), open_) == []
    with pytest.raises(InputError, match="cover"):
        assemble(c, layers, 0.25, AssemblyConfig(bridge_layers=2), cover[:, :5])


def _strip(x: float, y0: float, y1: float, z: float) -> np.ndarray:
    y = np.arange(y0, y1 + 1e-9, 0.03)
    return np.stack([np.full_like(y, x), y, np.full_like(y, z)], axis=1)


def test_a_strip_beside_a_nearer_person_part_is_hidden_a_lone_pole_is_not():
    # sensor at the origin looking along +x; cluster 0: a person 2.5 m away; cluster 1: a 9 cm strip of the
    # person behind it (3 m), its side ending where the nearer body begins; cluster 2: a lone pole at 3 m
    pts = np.concatenate([_strip(2.5, -0.2, 0.2, 1.1), _strip(3.0, 0.25, 0.34, 1.1), _strip(3.0, -1.5, -1.44, 1.1)])
    labels = np.repeat([0, 1, 2], [14, 4, 3])
    layers = np.array([4, 4, 4])
    origin, forward = np.array([0.0, 0.0, 1.2]), np.array([1.0, 0.0, -0.1])
    assert hidden_sides(pts, labels, layers, np.array([1, 2, 0]), origin, forward).tolist() == [True, False, False]
    # only nearer clusters of the given kind count (a desk beside a pole is no person in front)
    others = np.array([False, True, True])
    assert hidden_sides(pts, labels, layers, np.array([1]), origin, forward, others=others).tolist() == [False]
    # nor one of another layer
    assert hidden_sides(pts, labels, np.array([3, 4, 4]), np.array([1]), origin, forward).tolist() == [False]
