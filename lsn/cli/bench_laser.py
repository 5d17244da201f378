"""Speed of the laser detector: scans per second end to end and milliseconds per stage.

End to end is what ``lsn detect laser`` costs by default (segmentation, features,
classification, pairing, and the still scanner's static background:
:meth:`LaserLegDetector.detect_batch` with ``background=``) on scans already in memory
(reading the bag is not counted); ``scans_per_s_without_background`` is ``detect_batch``
alone, the Python API's default. The stage times come from running each stage alone on
the same batches.
"""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lsn.errors import InputError
from lsn.laser.detector import LaserLegDetector, apply_background
from lsn.laser.features import compute_features
from lsn.laser.people import pair_legs_batch
from lsn.laser.segmentation import segment_scans
from lsn.scan import LaserScan


def _best(fn: Callable[[], Any], repeat: int) -> float:
    """Fastest of ``repeat`` runs (s): the least disturbed by other load on the machine."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench(
    detector: LaserLegDetector, scans: Sequence[LaserScan], batch_size: int = 256, repeat: int = 5
) -> dict[str, Any]:
    """Time the detector on ``scans``.

    Parameters
    ----------
    detector : fitted LaserLegDetector
    scans : sequence of LaserScan
        All with one beam count.
    batch_size : int
        Scans handed to ``detect_batch`` at once (1: scan by scan, as a live node would).
    repeat : int
        Each measurement is the fastest of this many runs.

    Returns
    -------
    dict
        ``scans_per_s`` (end to end at ``batch_size``), ``single_scan_per_s`` (batch 1),
        ``ms_per_scan`` per stage, cluster and leg counts, ``peak_rss_mb`` and the load average.
    """
    if len(scans) == 0:
        raise InputError("bench needs at least one scan")
    if batch_size < 1 or repeat < 1:
        raise InputError(f"batch_size and repeat must be >= 1, got {batch_size}, {repeat}")
    cfg = detector.config
    n = len(scans)
    batches = [scans[i : i + batch_size] for i in range(0, n, batch_size)]
    detector.detect_batch(scans[: min(n, batch_size)])  # warm up (imports, caches)

    def default() -> None:  # as lsn detect laser: one background through the recording
        bg = detector.static_background()
        for b in batches:
            detector.detect_batch(b, background=bg)

    plain = [detector.detect_batch(b) for b in batches]

    def background_alone() -> None:  # the same background on the detections of detect_batch alone
        bg = detector.static_background()
        for b, d in zip(batches, plain):
            apply_background(bg, b, d, cfg.pairing.min_score)

    t_all = _best(default, repeat)
    t_plain = _best(lambda: [detector.detect_batch(b) for b in batches], repeat)
    t_bg = _best(background_alone, repeat)
    n_single = min(n, 200)
    t_single = _best(lambda: [detector.detect(s) for s in scans[:n_single]], max(1, repeat // 2))
    # Stage by stage on the same batches.
    segs = [segment_scans(b, cfg.segmentation) for b in batches]
    feats = [compute_features(s, cfg.features) for s in segs]
    scores = [detector.classifier_.decision_scores(X) for X in feats]
    t_seg = _best(lambda: [segment_scans(b, cfg.segmentation) for b in batches], repeat)
    t_feat = _best(lambda: [compute_features(s, cfg.features) for s in segs], repeat)
    t_clf = _best(lambda: [detector.classifier_.decision_scores(X) for X in feats], repeat)
    legs = []
    for s, sc in zip(segs, scores):
        is_leg = np.flatnonzero(sc >= cfg.classifier.threshold)
        legs.append((s.centroids()[is_leg], sc[is_leg], s.scan[is_leg], s.n_scans))
    t_pair = _best(lambda: [pair_legs_batch(p, q, k, m, cfg.pairing) for p, q, k, m in legs], repeat)
    n_clusters = int(sum(s.n_clusters for s in segs))
    n_legs = int(sum(len(q) for _, q, _, _ in legs))
    return {
        "scans": n,
        "beams": scans[0].n_beams,
        "batch_size": batch_size,
        "scans_per_s": n / t_all,
        "scans_per_s_without_background": n / t_plain,
        "single_scan_per_s": n_single / t_single,
        "ms_per_scan": {
            "segmentation": 1e3 * t_seg / n,
            "features": 1e3 * t_feat / n,
            "classification": 1e3 * t_clf / n,
            "pairing": 1e3 * t_pair / n,
            "static_background": 1e3 * t_bg / n,
            "end_to_end": 1e3 * t_all / n,
        },
        "clusters_per_scan": n_clusters / n,
        "legs_per_scan": n_legs / n,
        "feature_set": cfg.features.set,
        "classifier": cfg.classifier.kind,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "load_average_1min": os.getloadavg()[0],
        "cpu_count": os.cpu_count(),
        "repeat": repeat,
        "timing": "fastest of `repeat` runs, scans in memory (bag reading not counted)",
        "floor": "none: 2D scans, detected in the laser's own frame",
        "threads": "1: the detector runs in the calling thread (numpy, no worker threads), as `lsn detect laser`",
    }


def describe(result: dict[str, Any]) -> str:
    """A few human-readable lines of a :func:`bench` result."""
    ms = result["ms_per_scan"]
    return "\n".join(
        [
            f"laser detector on {result['scans']} scans of {result['beams']} beams "
            f"({result['feature_set']} features, {result['classifier']}):",
            f"  end to end: {result['scans_per_s']:.0f} scans/s at batch {result['batch_size']} with the static "
            f"background (lsn detect laser's default), {result['scans_per_s_without_background']:.0f} without; "
            f"{result['single_scan_per_s']:.0f} scans/s scan by scan (without)",
            "  ms per scan: " + ", ".join(f"{k} {v:.4f}" for k, v in ms.items()),
            f"  {result['clusters_per_scan']:.1f} clusters and {result['legs_per_scan']:.2f} legs per scan; "
            f"peak RSS {result['peak_rss_mb']:.0f} MB; load average {result['load_average_1min']:.1f} "
            f"on {result['cpu_count']} CPUs",
            f"  floor: {result['floor']}; threads: {result['threads']}",
        ]
    )


def synthetic_scans(n: int, seed: int = 0) -> list[LaserScan]:
    """``n`` 768-beam scans of a room with two people, for benchmarks without the shared data."""
    from lsn.sim.analytic_laser import Scene2D, cast

    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        legs = []
        for _ in range(2):
            p = np.array([rng.uniform(1, 4), rng.uniform(-2, 2)])
            legs += [[p[0], p[1] - 0.1, 0.06], [p[0], p[1] + 0.1, 0.06]]
        posts = [[rng.uniform(1, 5), rng.uniform(-3, 3), 0.2] for _ in range(3)]
        walls = [[6, -6, 6, 6], [-6, 6, 6, 6], [-6, -6, 6, -6], [2, -3, 3, -3]]
        out.append(cast(Scene2D(np.array(legs + posts), np.array(walls, float)), noise=0.01, rng=rng, stamp=float(i))[0])
    return out
