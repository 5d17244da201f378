"""The 2D laser scan, as read from a bag or produced by the simulator.

A scan keeps the raw ranges, so that "no return" (inf, NaN, 0, or outside the
range limits) stays distinguishable from a real range: :meth:`LaserScan.valid`
says which beams returned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lsn.errors import InputError


@dataclass(frozen=True)
class LaserScan:
    """One sweep of a 2D laser scanner (the fields of ``sensor_msgs/LaserScan``).

    Attributes
    ----------
    ranges : ndarray of shape (n_beams,), float64
        Raw ranges in metres; inf, NaN, 0 or out-of-limit values mean no return.
    angle_min : float
        Angle of the first beam (rad), counter-clockwise from the x axis.
    angle_increment : float
        Angle between beams (rad).
    range_min, range_max : float
        The sensor's limits (m); ranges outside them are no returns.
    stamp : float
        Time of the scan (s).
    frame_id : str
        Frame the scan is expressed in.
    intensities : ndarray of shape (n_beams,) or None
    """

    ranges: np.ndarray
    angle_min: float
    angle_increment: float
    range_min: float = 0.0
    range_max: float = float("inf")
    stamp: float = 0.0
    frame_id: str = "laser"
    intensities: np.ndarray | None = None

    def __post_init__(self) -> None:
        ranges = np.asarray(self.ranges)
        if ranges.ndim != 1:
            raise InputError(f"LaserScan.ranges must be 1-D, got shape {ranges.shape}")
        if not np.issubdtype(ranges.dtype, np.number):
            raise InputError(f"LaserScan.ranges must be numeric, got dtype {ranges.dtype}")
        object.__setattr__(self, "ranges", ranges.astype(np.float64, copy=False))
        if self.intensities is not None:
            inten = np.asarray(self.intensities, dtype=np.float64)
            if inten.shape != ranges.shape:
                raise InputError(f"LaserScan.intensities shape {inten.shape} != ranges shape {ranges.shape}")
            object.__setattr__(self, "intensities", inten)
        for name in ("angle_min", "angle_increment", "range_min", "range_max", "stamp"):
            try:
                value = float(getattr(self, name))
            except (TypeError, ValueError) as exc:
                raise InputError(f"LaserScan.{name} must be a number, got {getattr(self, name)!r}") from exc
            if np.isnan(value):
                raise InputError(f"LaserScan.{name} is NaN")
            object.__setattr__(self, name, value)
        if not np.isfinite(self.angle_increment) or self.angle_increment == 0.0 or abs(self.angle_increment) > 2 * np.pi:
            raise InputError(
                f"LaserScan.angle_increment must be finite, non-zero and at most 2 pi, got {self.angle_increment}")
        if not abs(self.angle_min) <= 2 * np.pi:  # inf or 1e300: every beam's direction would be NaN or noise
            raise InputError(f"LaserScan.angle_min must be an angle in [-2 pi, 2 pi] (rad), got {self.angle_min}")
        if not np.isfinite(self.stamp):
            raise InputError(f"LaserScan.stamp must be finite, got {self.stamp}")

    @property
    def n_beams(self) -> int:
        """Number of beams."""
        return int(self.ranges.shape[0])

    def angles(self) -> np.ndarray:
        """Angle of every beam, shape (n_beams,)."""
        return self.angle_min + self.angle_increment * np.arange(self.n_beams)

    def valid(self) -> np.ndarray:
        """Boolean mask of beams with a real return, shape (n_beams,)."""
        r = self.ranges
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(r) & (r > 0.0) & (r >= self.range_min) & (r <= self.range_max)
        return ok

    def points(self, *, only_valid: bool = True) -> np.ndarray:
        """Cartesian x, y of the beams in the scan frame, shape (n, 2).

        With ``only_valid=False`` every beam is returned and no-return beams are NaN.
        """
        a = self.angles()
        r = self.ranges.copy()
        ok = self.valid()
        if only_valid:
            r, a = r[ok], a[ok]
        else:
            r[~ok] = np.nan
        return np.column_stack([r * np.cos(a), r * np.sin(a)])


def scan_geometry(scans: list[LaserScan] | tuple[LaserScan, ...]) -> dict[str, object]:
    """What a scanner's scans are: beam counts, field of view, angular step, range limits and no-return shares.

    Parameters
    ----------
    scans : sequence of LaserScan (e.g. the first hundred of a topic)

    Returns
    -------
    dict
        ``scans``; ``beams`` (sorted distinct beam counts); ``fov_deg`` ((n_beams - 1) * step of the first
        scan), ``step_deg``, ``angle_min_deg``, ``angle_max_deg``, ``range_min``, ``range_max`` of the first
        scan; ``no_return`` (share of all beams without a return) and its parts ``zero``, ``inf``, ``nan``,
        ``below_min`` (finite, > 0, below range_min: error codes such as Hokuyo's 1 mm), ``above_max``;
        ``returns_min``, ``returns_median``, ``returns_max`` (m, of the returning beams); ``rate_hz``, scans a
        second from the median step between stamps (NaN for one scan or stamps that do not advance: such scans
        give the static background of ``lsn detect laser`` no time).
    """
    if not scans:
        raise InputError("scan_geometry needs at least one scan")
    s0 = scans[0]
    step = float(np.degrees(s0.angle_increment))
    r = np.concatenate([s.ranges for s in scans])
    lo = np.concatenate([np.full(s.n_beams, s.range_min) for s in scans])
    hi = np.concatenate([np.full(s.n_beams, s.range_max) for s in scans])
    with np.errstate(invalid="ignore"):
        zero = r == 0.0
        inf = np.isinf(r)
        nan = np.isnan(r)
        below = np.isfinite(r) & (r > 0.0) & (r < lo)
        above = np.isfinite(r) & (r > hi)
    ok = np.concatenate([s.valid() for s in scans])
    n = max(r.size, 1)
    rv = r[ok]
    dt = float(np.median(np.diff([s.stamp for s in scans]))) if len(scans) > 1 else 0.0
    return {
        "scans": len(scans),
        "beams": sorted({s.n_beams for s in scans}),
        "fov_deg": abs(step) * (s0.n_beams - 1),
        "step_deg": step,
        "angle_min_deg": float(np.degrees(s0.angle_min)),
        "angle_max_deg": float(np.degrees(s0.angle_min + s0.angle_increment * (s0.n_beams - 1))),
        "range_min": s0.range_min,
        "range_max": s0.range_max,
        "no_return": float(np.count_nonzero(~ok) / n),
        "zero": float(np.count_nonzero(zero) / n),
        "inf": float(np.count_nonzero(inf) / n),
        "nan": float(np.count_nonzero(nan) / n),
        "below_min": float(np.count_nonzero(below) / n),
        "above_max": float(np.count_nonzero(above) / n),
        "returns_min": float(rv.min()) if rv.size else float("nan"),
        "returns_median": float(np.median(rv)) if rv.size else float("nan"),
        "returns_max": float(rv.max()) if rv.size else float("nan"),
        "rate_hz": 1.0 / dt if dt > 0 else float("nan"),
    }
