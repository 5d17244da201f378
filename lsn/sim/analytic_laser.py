"""Exact 2D ray casting of circles and line segments into a :class:`~lsn.scan.LaserScan`.

A tiny, dependency-free scene model for tests and quick studies: legs are circles,
walls and furniture are segments. Each beam returns the nearest hit and the index
of the shape it hit (circles first, then segments; -1 for no return).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.errors import InputError
from lsn.scan import LaserScan


@dataclass(frozen=True)
class Scene2D:
    """Circles (legs, posts) and segments (walls) in the laser frame.

    Attributes
    ----------
    circles : ndarray of shape (n_circles, 3)
        Centre x, y and radius of each circle.
    segments : ndarray of shape (n_segments, 4)
        x1, y1, x2, y2 of each segment.
    """

    circles: np.ndarray
    segments: np.ndarray

    def __post_init__(self) -> None:
        c = np.asarray(self.circles, dtype=np.float64).reshape(-1, 3)
        s = np.asarray(self.segments, dtype=np.float64).reshape(-1, 4)
        if np.any(c[:, 2] <= 0):
            raise InputError("Scene2D: circle radii must be > 0")
        object.__setattr__(self, "circles", c)
        object.__setattr__(self, "segments", s)


def cast(
    scene: Scene2D,
    n_beams: int = 768,
    angle_min: float = -2.356194496154785,
    angle_increment: float = 0.006135923322290182,
    range_max: float = 11.0,
    range_min: float = 0.03,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    stamp: float = 0.0,
) -> tuple[LaserScan, np.ndarray]:
    """Ray cast ``scene`` from the origin.

    Parameters
    ----------
    scene : Scene2D
    n_beams, angle_min, angle_increment, range_max, range_min
        Scanner geometry (defaults: the 768-beam, 270 deg scanner of the leg_tracker bags).
    noise : float
        Standard deviation (m) of Gaussian range noise (needs ``rng``).
    rng : numpy.random.Generator, optional
    stamp : float

    Returns
    -------
    scan : LaserScan
        No-return beams have range inf.
    hit : ndarray of shape (n_beams,), int
        Index of the shape hit by each beam: circles 0..n_c-1, segments n_c.., -1 for none.
    """
    a = angle_min + angle_increment * np.arange(n_beams)
    d = np.column_stack([np.cos(a), np.sin(a)])
    best = np.full(n_beams, np.inf)
    hit = np.full(n_beams, -1, dtype=np.int64)
    nc = scene.circles.shape[0]
    for i, (cx, cy, r) in enumerate(scene.circles):
        b = d[:, 0] * cx + d[:, 1] * cy
        disc = b * b - (cx * cx + cy * cy - r * r)
        with np.errstate(invalid="ignore"):
            t = b - np.sqrt(disc)
        ok = (disc >= 0) & (t > 0) & (t < best)
        best = np.where(ok, t, best)
        hit = np.where(ok, i, hit)
    for j, (x1, y1, x2, y2) in enumerate(scene.segments):
        ex, ey = x2 - x1, y2 - y1
        den = d[:, 0] * ey - d[:, 1] * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (x1 * ey - y1 * ex) / den
            u = (x1 * d[:, 1] - y1 * d[:, 0]) / den
        ok = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1) & (t < best)
        best = np.where(ok, t, best)
        hit = np.where(ok, nc + j, hit)
    if noise > 0:
        if rng is None:
            raise InputError("cast: noise > 0 needs an rng")
        best = best + rng.normal(0.0, noise, n_beams)
    out_of_range = ~(best <= range_max)
    best = np.where(out_of_range, np.inf, best)
    hit = np.where(out_of_range, -1, hit)
    scan = LaserScan(best, angle_min, angle_increment, range_min=range_min, range_max=range_max, stamp=stamp)
    return scan, hit
