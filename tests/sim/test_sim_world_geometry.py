"""Mesh primitives: watertight, outward-facing, the right size."""

from __future__ import annotations

import numpy as np
import pytest

from lsn.errors import InputError
from lsn.sim import geometry as g
from lsn.sim.scene import Mesh

P0 = np.array([0.1, -0.2, 0.3])
P1 = np.array([0.4, 0.5, 1.3])
L = float(np.linalg.norm(P1 - P0))


@pytest.mark.parametrize(
    ("mesh", "volume", "rel"),
    [
        (g.box((0, 0, 0), (1, 2, 3)), 6.0, 1e-12),
        (g.oriented_box((1, 1, 1), (0.5, 0.4, 0.2), yaw=0.7), 0.04, 1e-12),
        (g.cylinder(P0, P1, 0.2, segments=64), np.pi * 0.04 * L, 0.01),
        (g.frustum(P0, P1, 0.3, 0.1, segments=64), np.pi * L / 3 * (0.09 + 0.03 + 0.01), 0.01),
        (g.frustum(P0, P1, 0.3, 0.0, segments=64), np.pi * L / 3 * 0.09, 0.01),
        (g.capsule(P0, P1, 0.1, segments=48, cap_rings=12), np.pi * 0.01 * L + 4 / 3 * np.pi * 0.001, 0.01),
        (g.ellipsoid(P0, (0.3, 0.2, 0.1), g.rot_x(0.4), segments=64, rings=32), 4 / 3 * np.pi * 0.006, 0.01),
        (g.sphere(P1, 0.5, segments=64, rings=32), 4 / 3 * np.pi * 0.125, 0.01),
        (g.superellipsoid(P0, (0.3, 0.2, 0.1), exponent=0.4, vertical_exponent=0.5, segments=16, rings=8), None, 0),
        (g.elliptic_frustum(P0, P1, (0.2, 0.1), (0.3, 0.25), np.array([0, 0, 1.0]), segments=64),
         None, 0),
    ],
)
def test_primitives_closed_outward(mesh: Mesh, volume: float | None, rel: float) -> None:
    assert g.is_closed(mesh)
    vol = g.signed_volume(mesh)
    assert vol > 0
    if volume is not None:
        assert vol == pytest.approx(volume, rel=rel)


def test_capsule_extends_by_radius_and_tapers() -> None:
    m = g.capsule(np.zeros(3), np.array([0.0, 0.0, 1.0]), 0.1, 0.05, segments=12, cap_rings=3)
    lo, hi = g.mesh_bounds(m)
    assert lo[2] == pytest.approx(-0.1)
    assert hi[2] == pytest.approx(1.05)
    assert hi[0] == pytest.approx(0.1)
    assert len(m.triangles) == 12 * 2 + 12 * 2 * 5


def test_capsules_batch_equals_single_capsules() -> None:
    rng = np.random.default_rng(0)
    p0, p1 = rng.normal(size=(6, 3)), rng.normal(size=(6, 3))
    r0, r1 = rng.uniform(0.02, 0.1, 6), rng.uniform(0.02, 0.1, 6)
    batch = g.capsules(p0, p1, r0, r1, segments=8, cap_rings=2)
    single = Mesh.concatenate([g.capsule(p0[i], p1[i], r0[i], r1[i], segments=8, cap_rings=2) for i in range(6)])
    np.testing.assert_allclose(batch.vertices, single.vertices, atol=1e-12)
    np.testing.assert_array_equal(batch.triangles, single.triangles)
    assert g.is_closed(batch)


def test_box_and_oriented_box_extents() -> None:
    lo, hi = g.mesh_bounds(g.oriented_box((1.0, 2.0, 0.5), (2.0, 1.0, 1.0), yaw=np.pi / 2))
    np.testing.assert_allclose(lo, [0.5, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(hi, [1.5, 3.0, 1.0], atol=1e-12)


def test_is_closed_detects_holes_and_flips() -> None:
    m = g.box((0, 0, 0), (1, 1, 1))
    assert not g.is_closed(Mesh(m.vertices, m.triangles[1:]))
    flipped = m.triangles.copy()
    flipped[0] = flipped[0, ::-1]
    assert not g.is_closed(Mesh(m.vertices, flipped))
    inside_out = Mesh(m.vertices, m.triangles[:, ::-1])
    assert g.is_closed(inside_out) and g.signed_volume(inside_out) == pytest.approx(-1.0)


def test_rotations() -> None:
    np.testing.assert_allclose(g.rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(g.rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(g.rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-12)
    axis = np.array([1.0, 2.0, 3.0])
    r = g.rotation_matrix(axis, 0.7)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r @ axis, axis, atol=1e-12)
    t = g.axis_angle_transform([0, 0, 1], np.pi / 2, (1, 2, 3))
    np.testing.assert_allclose(t @ [1, 0, 0, 1], [1, 3, 3, 1], atol=1e-12)
    np.testing.assert_allclose(g.yaw_transform(np.pi / 2, (1, 2, 3)), t, atol=1e-12)


def test_bad_input_is_rejected() -> None:
    with pytest.raises(InputError, match="coincide"):
        g.cylinder(P0, P0, 0.1)
    with pytest.raises(InputError, match="lo < hi"):
        g.box((0, 0, 0), (1, -1, 1))
    with pytest.raises(InputError, match="radius"):
        g.cylinder(P0, P1, 0.0)
    with pytest.raises(InputError, match="axis"):
        g.rotation_matrix(np.zeros(3), 1.0)
