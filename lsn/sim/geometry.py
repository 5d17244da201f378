"""Closed triangle-mesh primitives and rigid transforms for the simulated world.

Every primitive is watertight (each edge shared by exactly two triangles, in
opposite directions) with outward-facing triangles (counter-clockwise seen from
outside), so its signed volume is positive. Shapes of revolution are built from
rings of ``segments`` vertices between two fan-closed ends; curved surfaces are
kept coarse (10-16 segments) so that a person stays at 1-3k triangles and a
whole Kinect frame ray casts quickly.

All points are ``(3,)`` or ``(n, 3)`` float64 arrays in metres; transforms are
4x4 homogeneous matrices.
"""

from __future__ import annotations

import functools

import numpy as np

from lsn.errors import InputError
from lsn.sim.scene import Mesh

__all__ = [
    "axis_angle_transform",
    "box",
    "capsule",
    "capsules",
    "cylinder",
    "elliptic_frustum",
    "ellipsoid",
    "frustum",
    "is_closed",
    "mesh_bounds",
    "oriented_box",
    "rotation_matrix",
    "rot_x",
    "rot_y",
    "rot_z",
    "signed_volume",
    "slice_points",
    "sphere",
    "superellipsoid",
    "transform",
    "yaw_transform",
]


# ----------------------------------------------------------------------------- rotations


def rot_x(angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` (rad) about the x axis."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` (rad) about the y axis (positive tips +z towards +x)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` (rad) about the z axis (yaw, counter-clockwise seen from above)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_matrix(axis: np.ndarray, angle: float) -> np.ndarray:
    """3x3 rotation by ``angle`` (rad) about ``axis`` (any non-zero length), Rodrigues' formula."""
    axis = np.asarray(axis, dtype=np.float64)
    n = np.linalg.norm(axis)
    if axis.shape != (3,) or not n > 0:
        raise InputError(f"rotation axis must be a non-zero 3-vector, got {axis!r}")
    k = axis / n
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * kx + (1.0 - np.cos(angle)) * (kx @ kx)


def transform(rotation: np.ndarray | None = None, translation: np.ndarray | None = None) -> np.ndarray:
    """4x4 homogeneous transform from a 3x3 ``rotation`` (identity) and a ``translation`` (zero)."""
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = np.asarray(rotation, dtype=np.float64)
    if translation is not None:
        t[:3, 3] = np.asarray(translation, dtype=np.float64)
    return t


def yaw_transform(yaw: float, translation: np.ndarray | tuple[float, ...] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """4x4 transform: rotate by ``yaw`` (rad) about z, then translate (a 2- or 3-vector)."""
    tr = np.zeros(3)
    tr[: len(translation)] = np.asarray(translation, dtype=np.float64)
    return transform(rot_z(yaw), tr)


def axis_angle_transform(
    axis: np.ndarray, angle: float, translation: np.ndarray | tuple[float, ...] = (0.0, 0.0, 0.0)
) -> np.ndarray:
    """4x4 transform: rotate by ``angle`` (rad) about ``axis`` through the origin, then translate."""
    return transform(rotation_matrix(axis, angle), np.asarray(translation, dtype=np.float64))


def _frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (u, v) with (u, v, axis) a right-handed orthonormal frame."""
    a = axis / np.linalg.norm(axis)
    if abs(a[0]) < 0.9:  # u = (1, 0, 0) x a
        u = np.array([0.0, -a[2], a[1]])
    else:  # u = (0, 1, 0) x a
        u = np.array([a[2], 0.0, -a[0]])
    u /= np.linalg.norm(u)
    v = np.array([a[1] * u[2] - a[2] * u[1], a[2] * u[0] - a[0] * u[2], a[0] * u[1] - a[1] * u[0]])
    return u, v


# ----------------------------------------------------------------------------- mesh building


@functools.lru_cache(maxsize=256)
def _tube_triangles(k: int, s: int) -> np.ndarray:
    """Triangles of :func:`_tube` for ``k`` rings of ``s`` vertices (read-only, cached)."""
    i_start, i_end = k * s, k * s + 1
    j = np.arange(s)
    jn = (j + 1) % s
    tris = [np.stack([np.full(s, i_start), jn, j], axis=1)]
    for r in range(k - 1):
        a, b = r * s + j, r * s + jn
        c, d = (r + 1) * s + jn, (r + 1) * s + j
        tris.append(np.stack([a, b, c], axis=1))
        tris.append(np.stack([a, c, d], axis=1))
    last = (k - 1) * s
    tris.append(np.stack([np.full(s, i_end), last + j, last + jn], axis=1))
    out = np.concatenate(tris).astype(np.int32)
    out.setflags(write=False)
    return out


def _tube(rings: np.ndarray, start: np.ndarray, end: np.ndarray) -> Mesh:
    """Close ``rings`` (n_rings, segments, 3) with a fan to ``start`` before the first and ``end`` after the last.

    The rings must run from ``start`` to ``end`` and each ring counter-clockwise
    about that direction; the triangles then face outwards.
    """
    k, s = rings.shape[:2]
    verts = np.concatenate([rings.reshape(-1, 3), start[None], end[None]])
    return Mesh(verts, _tube_triangles(k, s))


def _revolve(p0: np.ndarray, p1: np.ndarray, s: np.ndarray, r: np.ndarray, segments: int,
             start: np.ndarray, end: np.ndarray) -> Mesh:
    """Surface of revolution about the axis p0 -> p1: rings at axial offsets ``s`` (m from p0) with radii ``r``."""
    axis = p1 - p0
    a = axis / np.linalg.norm(axis)
    u, v = _frame(a)
    theta = 2.0 * np.pi * np.arange(segments) / segments
    ring_dir = np.cos(theta)[:, None] * u + np.sin(theta)[:, None] * v  # (segments, 3)
    rings = p0 + s[:, None, None] * a + r[:, None, None] * ring_dir[None]
    return _tube(rings, start, end)


def _check_segment(p0: np.ndarray, p1: np.ndarray, segments: int, what: str) -> tuple[np.ndarray, np.ndarray]:
    p0 = np.asarray(p0, dtype=np.float64)
    p1 = np.asarray(p1, dtype=np.float64)
    if p0.shape != (3,) or p1.shape != (3,):
        raise InputError(f"{what}: end points must be 3-vectors, got shapes {p0.shape} and {p1.shape}")
    if not np.linalg.norm(p1 - p0) > 1e-9:
        raise InputError(f"{what}: the two end points coincide ({p0.tolist()})")
    if segments < 3:
        raise InputError(f"{what}: segments must be >= 3, got {segments}")
    return p0, p1


def box(lo: np.ndarray | tuple[float, float, float], hi: np.ndarray | tuple[float, float, float]) -> Mesh:
    """Axis-aligned box from corner ``lo`` (3,) to corner ``hi`` (3,): 8 vertices, 12 triangles."""
    lo = np.asarray(lo, dtype=np.float64)
    hi = np.asarray(hi, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi <= lo):
        raise InputError(f"box: need lo < hi in every axis, got lo={lo.tolist()} hi={hi.tolist()}")
    x = np.array([lo[0], hi[0]])
    y = np.array([lo[1], hi[1]])
    z = np.array([lo[2], hi[2]])
    verts = np.array([[x[i & 1], y[(i >> 1) & 1], z[(i >> 2) & 1]] for i in range(8)])
    tris = np.array(
        [
            [0, 2, 1], [1, 2, 3],  # z = lo
            [4, 5, 6], [5, 7, 6],  # z = hi
            [0, 1, 4], [1, 5, 4],  # y = lo
            [2, 6, 3], [3, 6, 7],  # y = hi
            [0, 4, 2], [2, 4, 6],  # x = lo
            [1, 3, 5], [3, 7, 5],  # x = hi
        ],
        dtype=np.int32,
    )
    return Mesh(verts, tris)


def oriented_box(center: np.ndarray | tuple[float, float, float], size: np.ndarray | tuple[float, float, float],
                 yaw: float = 0.0) -> Mesh:
    """Box of ``size`` (3,) (x, y, z extents before rotation) centred at ``center`` (3,), turned by ``yaw`` about z."""
    half = np.asarray(size, dtype=np.float64) / 2.0
    return box(-half, half).transformed(yaw_transform(yaw, np.asarray(center, dtype=np.float64)))


def frustum(p0: np.ndarray, p1: np.ndarray, r0: float, r1: float, segments: int = 12) -> Mesh:
    """Truncated cone from ``p0`` (radius ``r0``) to ``p1`` (radius ``r1``) with flat end caps.

    A zero radius gives a pointed end (a cone).
    """
    p0, p1 = _check_segment(p0, p1, segments, "frustum")
    if r0 < 0 or r1 < 0 or (r0 == 0 and r1 == 0):
        raise InputError(f"frustum: radii must be >= 0 and not both zero, got {r0}, {r1}")
    length = np.linalg.norm(p1 - p0)
    s, r = [], []
    if r0 > 0:
        s.append(0.0)
        r.append(r0)
    if r1 > 0:
        s.append(length)
        r.append(r1)
    return _revolve(p0, p1, np.array(s), np.array(r), segments, p0, p1)


def elliptic_frustum(p0: np.ndarray, p1: np.ndarray, radii0: tuple[float, float], radii1: tuple[float, float],
                     u_hint: np.ndarray, segments: int = 16) -> Mesh:
    """Frustum with elliptic ends: semi-axes ``radii0`` at ``p0`` and ``radii1`` at ``p1``, closed by flat caps.

    The first semi-axis of each pair lies along ``u_hint`` made perpendicular to
    the axis (e.g. a person's left-right direction for a skirt), the second along
    the third direction of the right-handed frame.
    """
    p0, p1 = _check_segment(p0, p1, segments, "elliptic_frustum")
    r0 = np.asarray(radii0, dtype=np.float64)
    r1 = np.asarray(radii1, dtype=np.float64)
    if r0.shape != (2,) or r1.shape != (2,) or np.any(r0 <= 0) or np.any(r1 <= 0):
        raise InputError(f"elliptic_frustum: radii must be pairs of positive numbers, got {radii0}, {radii1}")
    a = (p1 - p0) / np.linalg.norm(p1 - p0)
    u = np.asarray(u_hint, dtype=np.float64) - a * np.dot(np.asarray(u_hint, dtype=np.float64), a)
    if not np.linalg.norm(u) > 1e-9:
        u, _ = _frame(a)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    theta = 2.0 * np.pi * np.arange(segments) / segments
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    rings = np.stack([p0 + r0[0] * c * u + r0[1] * s * v, p1 + r1[0] * c * u + r1[1] * s * v])
    return _tube(rings, p0, p1)


def cylinder(p0: np.ndarray, p1: np.ndarray, radius: float, segments: int = 12) -> Mesh:
    """Closed cylinder of ``radius`` from ``p0`` to ``p1``."""
    if not radius > 0:
        raise InputError(f"cylinder: radius must be > 0, got {radius}")
    return frustum(p0, p1, radius, radius, segments)


def capsule(p0: np.ndarray, p1: np.ndarray, r0: float, r1: float | None = None, segments: int = 10,
            cap_rings: int = 3) -> Mesh:
    """Capsule from ``p0`` to ``p1``: hemispheres of radius ``r0`` and ``r1`` (default ``r0``) joined by a cone.

    The surface extends ``r0`` beyond ``p0`` and ``r1`` beyond ``p1`` (the points are joint centres).
    """
    p0, p1 = _check_segment(p0, p1, segments, "capsule")
    r1 = r0 if r1 is None else r1
    if not (r0 > 0 and r1 > 0):
        raise InputError(f"capsule: radii must be > 0, got {r0}, {r1}")
    if cap_rings < 1:
        raise InputError(f"capsule: cap_rings must be >= 1, got {cap_rings}")
    length = np.linalg.norm(p1 - p0)
    a = (p1 - p0) / length
    alpha0 = 0.5 * np.pi * np.arange(1, cap_rings + 1) / cap_rings  # from the p0 pole to the equator
    alpha1 = 0.5 * np.pi * np.arange(cap_rings, 0, -1) / cap_rings  # from the p1 equator to its pole
    s = np.concatenate([-r0 * np.cos(alpha0), length + r1 * np.cos(alpha1)])
    r = np.concatenate([r0 * np.sin(alpha0), r1 * np.sin(alpha1)])
    return _revolve(p0, p1, s, r, segments, p0 - r0 * a, p1 + r1 * a)


def capsules(p0: np.ndarray, p1: np.ndarray, r0: np.ndarray, r1: np.ndarray, segments: int = 10,
             cap_rings: int = 3) -> Mesh:
    """Many capsules at once (one mesh): ``p0``, ``p1`` (n, 3) joint centres, ``r0``, ``r1`` (n,) radii.

    The same surfaces as :func:`capsule` for each row, built without a Python loop per capsule.
    """
    p0 = np.asarray(p0, dtype=np.float64).reshape(-1, 3)
    p1 = np.asarray(p1, dtype=np.float64).reshape(-1, 3)
    r0 = np.broadcast_to(np.asarray(r0, dtype=np.float64), (len(p0),))
    r1 = np.broadcast_to(np.asarray(r1, dtype=np.float64), (len(p0),))
    axis = p1 - p0
    length = np.linalg.norm(axis, axis=1)
    if p1.shape != p0.shape or not np.all(length > 1e-9) or not (np.all(r0 > 0) and np.all(r1 > 0)):
        raise InputError("capsules: need matching (n, 3) end points that differ and radii > 0")
    if segments < 3 or cap_rings < 1:
        raise InputError(f"capsules: need segments >= 3 and cap_rings >= 1, got {segments}, {cap_rings}")
    a = axis / length[:, None]
    use_x = np.abs(a[:, 0]) < 0.9
    u = np.where(use_x[:, None], np.stack([np.zeros_like(a[:, 0]), -a[:, 2], a[:, 1]], axis=1),
                 np.stack([a[:, 2], np.zeros_like(a[:, 0]), -a[:, 0]], axis=1))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    v = np.cross(a, u)
    alpha0 = 0.5 * np.pi * np.arange(1, cap_rings + 1) / cap_rings
    alpha1 = 0.5 * np.pi * np.arange(cap_rings, 0, -1) / cap_rings
    s_off = np.concatenate([-r0[:, None] * np.cos(alpha0), length[:, None] + r1[:, None] * np.cos(alpha1)], axis=1)
    rad = np.concatenate([r0[:, None] * np.sin(alpha0), r1[:, None] * np.sin(alpha1)], axis=1)  # (n, k)
    theta = 2.0 * np.pi * np.arange(segments) / segments
    ring_dir = np.cos(theta)[None, :, None] * u[:, None] + np.sin(theta)[None, :, None] * v[:, None]  # (n, s, 3)
    rings = (p0[:, None, None] + s_off[:, :, None, None] * a[:, None, None]
             + rad[:, :, None, None] * ring_dir[:, None])  # (n, k, s, 3)
    n, k = rings.shape[:2]
    start = p0 - r0[:, None] * a
    end = p1 + r1[:, None] * a
    verts = np.concatenate([rings.reshape(n, -1, 3), start[:, None], end[:, None]], axis=1)
    per = verts.shape[1]
    tris = _tube_triangles(k, segments)[None] + (per * np.arange(n))[:, None, None]
    return Mesh(verts.reshape(-1, 3), tris.reshape(-1, 3))


def superellipsoid(center: np.ndarray, radii: np.ndarray | tuple[float, float, float], rotation: np.ndarray | None = None,
                   *, exponent: float = 1.0, vertical_exponent: float = 1.0, segments: int = 14,
                   rings: int = 7) -> Mesh:
    """Superellipsoid with semi-axes ``radii`` (3,) along the local x, y, z axes, turned by ``rotation`` (3x3).

    ``exponent`` shapes the horizontal cross-section: 1 is an ellipse, smaller is
    boxier (0.5 is a rounded rectangle), larger is more diamond-like;
    ``vertical_exponent`` does the same for the vertical profile. The local z
    axis runs from pole to pole through ``rings`` latitude rings.
    """
    radii = np.asarray(radii, dtype=np.float64)
    center = np.asarray(center, dtype=np.float64)
    if radii.shape != (3,) or np.any(radii <= 0):
        raise InputError(f"superellipsoid: radii must be three positive numbers, got {radii!r}")
    if segments < 3 or rings < 1:
        raise InputError(f"superellipsoid: need segments >= 3 and rings >= 1, got {segments}, {rings}")
    rot = np.eye(3) if rotation is None else np.asarray(rotation, dtype=np.float64)
    eta = -0.5 * np.pi + np.pi * np.arange(1, rings + 1) / (rings + 1)
    omega = 2.0 * np.pi * np.arange(segments) / segments

    def spow(x: np.ndarray, e: float) -> np.ndarray:
        return np.sign(x) * np.abs(x) ** e

    ce, se = spow(np.cos(eta), vertical_exponent)[:, None], spow(np.sin(eta), vertical_exponent)[:, None]
    cw, sw = spow(np.cos(omega), exponent)[None], spow(np.sin(omega), exponent)[None]
    shape = (rings, segments)
    local = np.stack([radii[0] * ce * cw, radii[1] * ce * sw, np.broadcast_to(radii[2] * se, shape)], axis=-1)
    world = local @ rot.T + center
    south = center - rot[:, 2] * radii[2]
    north = center + rot[:, 2] * radii[2]
    return _tube(world, south, north)


def ellipsoid(center: np.ndarray, radii: np.ndarray | tuple[float, float, float], rotation: np.ndarray | None = None,
              *, segments: int = 14, rings: int = 7) -> Mesh:
    """Ellipsoid with semi-axes ``radii`` (3,) along the local axes, turned by ``rotation`` (3x3)."""
    return superellipsoid(center, radii, rotation, exponent=1.0, segments=segments, rings=rings)


def sphere(center: np.ndarray, radius: float, *, segments: int = 12, rings: int = 6) -> Mesh:
    """Sphere of ``radius`` at ``center``."""
    return ellipsoid(center, (radius, radius, radius), segments=segments, rings=rings)


# ----------------------------------------------------------------------------- mesh queries


def signed_volume(mesh: Mesh) -> float:
    """Enclosed volume (m^3) of a closed mesh; positive when the triangles face outwards."""
    v = mesh.vertices[mesh.triangles]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


def is_closed(mesh: Mesh) -> bool:
    """True when every edge is used by exactly two triangles, once in each direction (watertight, consistently oriented)."""
    t = mesh.triangles
    if len(t) == 0:
        return False
    directed = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]).astype(np.int64)
    if np.any(directed[:, 0] == directed[:, 1]):
        return False
    n = int(t.max()) + 1
    fwd = directed[:, 0] * n + directed[:, 1]
    rev = directed[:, 1] * n + directed[:, 0]
    fwd_sorted = np.sort(fwd)
    if np.any(fwd_sorted[1:] == fwd_sorted[:-1]):
        return False  # the same directed edge twice: a fold or an edge of more than two triangles
    return bool(np.array_equal(fwd_sorted, np.sort(rev)))


def mesh_bounds(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds ``(lo, hi)``, each (3,), of a non-empty mesh."""
    if len(mesh.vertices) == 0:
        raise InputError("mesh_bounds: the mesh has no vertices")
    return mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)


def slice_points(mesh: Mesh, z: float) -> np.ndarray:
    """Points (n, 3) where the edges of ``mesh`` cross the horizontal plane at height ``z`` (its cross-section outline)."""
    t = mesh.triangles
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    a, b = mesh.vertices[edges[:, 0]], mesh.vertices[edges[:, 1]]
    da, db = a[:, 2] - z, b[:, 2] - z
    cross = (da * db < 0) | ((da == 0) & (db != 0))
    w = da[cross] / (da[cross] - db[cross])
    return a[cross] + w[:, None] * (b[cross] - a[cross])
