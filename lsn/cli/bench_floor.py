"""How far the floor fit wanders with its RANSAC sample, and how long it takes (``lsn bench floor``).

:func:`lsn.rgbd.floor.estimate_floor` samples the cloud at random (``FloorConfig.seed``); on one cloud
every seed should give the same floor. For each cloud the fit is run with seeds ``0 .. n - 1``:
the sensor height above the fitted floor (median, range, standard deviation), the angle of each
fitted normal to their median, how many fits lie more than 1 deg off it, how many found no floor,
and the median milliseconds of a fit.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from lsn.errors import NoFloorError
from lsn.rgbd.floor import FloorConfig, estimate_floor


def floor_stability(cloud: np.ndarray, seeds: int = 20, config: FloorConfig | None = None) -> dict[str, Any]:
    """The floor fit of one sensor-frame ``cloud`` ((n, 3) or organised (h, w, 3)) with ``seeds`` RANSAC seeds.

    Returns
    -------
    dict
        ``fits``, ``failed`` (no floor found, and the first reason), ``height_median``, ``height_min``,
        ``height_max``, ``height_sd`` (m), ``angle_max_deg`` (of a normal to the median normal),
        ``off_1deg`` (fits more than 1 deg off it), ``median_ms``.
    """
    config = FloorConfig() if config is None else config
    heights, normals, ms, reasons = [], [], [], []
    for seed in range(seeds):
        t = time.perf_counter()
        try:
            plane = estimate_floor(cloud, dataclasses.replace(config, seed=seed))
        except NoFloorError as exc:  # (any other bad input is the caller's error, not a fit that found nothing)
            reasons.append(str(exc))
            continue
        ms.append((time.perf_counter() - t) * 1e3)
        heights.append(float(plane[3]))
        normals.append(plane[:3])
    out: dict[str, Any] = {"fits": seeds, "failed": len(reasons), "first_failure": reasons[0] if reasons else None}
    if not heights:
        return out
    n = np.asarray(normals)
    med = np.median(n, axis=0)
    med /= np.linalg.norm(med)
    angle = np.degrees(np.arccos(np.clip(n @ med, -1.0, 1.0)))
    h = np.asarray(heights)
    out.update(height_median=float(np.median(h)), height_min=float(h.min()), height_max=float(h.max()),
               height_sd=float(h.std()), angle_max_deg=float(angle.max()), off_1deg=int(np.sum(angle > 1.0)),
               median_ms=float(np.median(ms)))
    return out
