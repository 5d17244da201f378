"""Training data and training of the laser detector across scanners (what ``lsn train laser`` runs).

The data (:func:`training_data`):

* the real leg_tracker bags (positive bags: labelled legs and the person they belong to; the
  negative bag: every cluster background), read at their own 0.35 deg step and with their beams
  decimated (``decimate``: x2 = 0.70 deg, x3 = 1.05 deg), so that the same legs and furniture
  are seen as coarser scanners see them;
* simulated recordings for every scanner preset of ``sim_scanners``
  (:data:`lsn.studies.laser_sim.PEOPLE_SCANNERS`: SICK LMS1xx and TiM, Hokuyo UTM-30LX and
  URG-04LX, RPLidar A, the leg_tracker scanner): rooms with walking people (clothing, build and
  gait drawn per person) and furnished empty rooms, both with leg-height clutter (chair and table
  legs, stools and office chairs, poles, posts, boxes, wall corners), with the scanner's noise,
  beam width, mixed pixels, dropouts and height drawn per sequence (domain randomisation).

The training (:func:`train_detector`):

1. out-of-fold leg scores: the leg classifier is trained ``folds`` times, each time without one
   fold of recordings (a bag and its decimated copies stay in one fold), and scores the fold left out;
2. hard negatives: background clusters of the all-negative recordings (the negative bag, the
   empty rooms) that scored as legs out of fold weigh ``hard_negative_weight`` in the final fit;
3. person hypotheses (:func:`lsn.laser.people.person_candidates`) from the out-of-fold scores,
   labelled 1 within ``person_radius`` of a person, train the person model: its score is then
   the probability that a hypothesis is a person, as scores on unseen data are;
4. the leg classifier on all the data, with the weights, and the person model.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lsn.config import field, to_dict
from lsn.data import data_path
from lsn.errors import InputError
from lsn.laser.classifiers import LegClassifier
from lsn.laser.data import (
    LEG_TRACKER_DIR,
    NEGATIVE_BAGS,
    NEGATIVE_TOPICS,
    POSITIVE_BAGS,
    ClusterSet,
    cached_cluster_set,
    load_negative_bag,
    load_positive_bag,
)
from lsn.laser.detector import LaserDetectorConfig, LaserLegDetector
from lsn.laser.people import PERSON_FEATURES, PairingConfig, person_candidates
from lsn.studies.laser_sim import PEOPLE_SCANNERS, SCANNERS, SimRecordingConfig, cluster_sets, simulate

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class LaserTrainingConfig:
    """What the laser detector is trained on, and how."""

    decimate: tuple[int, ...] = field((1, 2, 3), description="the real bags are read with every k-th beam for each k")
    sim_scanners: tuple[str, ...] = field(
        PEOPLE_SCANNERS, description="simulated scanner presets (lsn.sim.laser.SCANNER_PRESETS); () for real data only")
    sim_sequences: int = field(6, description="simulated rooms with walking people, per scanner")
    sim_empty_sequences: int = field(2, description="simulated furnished rooms with nobody, per scanner")
    sim_frames: int = field(30, description="scans per simulated room")
    sim_people: int = field(3, description="walking people per simulated room")
    sim_clutter_per_m2: float = field(0.15, description="leg-height clutter items per m^2 of simulated floor")
    randomise: bool = field(True, description="draw each simulated scanner's imperfections per sequence")
    folds: int = field(3, description="folds of recordings for the out-of-fold leg scores")
    hard_negative_weight: float = field(
        3.0, description="weight of background clusters of all-negative recordings that scored as legs out of fold")
    hard_negative_score: float = field(0.5, description="out-of-fold leg score from which such a cluster is hard")
    person_radius: float = field(0.4, description="a person hypothesis this close (m) to a person is a person")
    seed: int = field(0, description="seed of the simulation, the folds and the classifiers")

    def __post_init__(self) -> None:
        object.__setattr__(self, "decimate", tuple(int(k) for k in self.decimate))
        object.__setattr__(self, "sim_scanners", tuple(self.sim_scanners))
        if not self.decimate or any(k < 1 for k in self.decimate):
            raise InputError(f"LaserTrainingConfig.decimate must be factors >= 1, got {self.decimate}")
        unknown = [s for s in self.sim_scanners if s not in SCANNERS]
        if unknown:
            raise InputError(f"LaserTrainingConfig.sim_scanners: unknown {unknown}; known: {', '.join(SCANNERS)}")
        if self.sim_sequences < 0 or self.sim_empty_sequences < 0 or self.sim_frames < 1:
            raise InputError("LaserTrainingConfig: sim_sequences, sim_empty_sequences >= 0 and sim_frames >= 1")
        if self.folds < 2:
            raise InputError(f"LaserTrainingConfig.folds must be >= 2, got {self.folds}")
        if self.hard_negative_weight < 0:
            raise InputError(f"LaserTrainingConfig.hard_negative_weight must be >= 0, got {self.hard_negative_weight}")


NEGATIVE_SOURCE = re.compile(r"(^negative|:empty_)")
"""Sources in which every cluster is background (the negative bag's topics, the simulated empty rooms)."""


def recording_of(source: str) -> str:
    """The recording a source comes from: its name without the decimation suffix (``@x2``)."""
    return re.sub(r"@x\d+$", "", source)


def real_training_data(
    config: LaserDetectorConfig,
    training: LaserTrainingConfig,
    positive: Sequence[str | Path] | None = None,
    negative: Sequence[tuple[str | Path, Sequence[str]]] | None = None,
) -> ClusterSet:
    """The real bags at every decimation of ``training.decimate`` (defaults: the shared leg_tracker bags).

    ``negative`` lists (bag, LaserScan topics) pairs.
    """

    pos = [Path(p) for p in positive] if positive is not None else [data_path(*LEG_TRACKER_DIR, b) for b in POSITIVE_BAGS]
    neg = ([(Path(p), tuple(t)) for p, t in negative] if negative is not None
           else [(data_path(*LEG_TRACKER_DIR, b), NEGATIVE_TOPICS) for b in NEGATIVE_BAGS])
    seg, feat = config.segmentation, config.features
    sets = []
    for k in training.decimate:
        sets += [load_positive_bag(p, seg, feat, decimate=k) for p in pos]
        sets += [load_negative_bag(p, seg, feat, topics=t, decimate=k) for p, t in neg]
    return ClusterSet.concatenate(sets)


def sim_training_data(config: LaserDetectorConfig, training: LaserTrainingConfig) -> ClusterSet | None:
    """Simulated rooms for every scanner of ``training.sim_scanners`` (cached in :func:`lsn.data.cache_dir`).

    Sources are named ``<scanner>:<recording>`` (people) and ``<scanner>:empty_<recording>`` (nobody).
    """
    sets = []
    for i, scanner in enumerate(training.sim_scanners):
        for n_people, n_seq, tag in ((training.sim_people, training.sim_sequences, ""),
                                     (0, training.sim_empty_sequences, "empty_")):
            if n_seq == 0:
                continue
            sim = SimRecordingConfig(
                n_sequences=n_seq, n_frames=training.sim_frames, n_people=n_people, scanner=scanner,
                clutter_per_m2=training.sim_clutter_per_m2, randomise_scanner=training.randomise,
                seed=training.seed * 1000 + 17 * i + (7 if tag else 0),
            )

            def build(sim: SimRecordingConfig = sim, scanner: str = scanner, tag: str = tag) -> ClusterSet:
                log.info("simulating %d %s rooms for the %s scanner", sim.n_sequences, tag or "people", scanner)
                cs = cluster_sets(simulate(sim), config.segmentation, config.features)
                cs.sources = [f"{scanner}:{tag}{s}" for s in cs.sources]
                cs.stats = {f"{scanner}:{tag}{k}": v for k, v in cs.stats.items()}
                return cs

            what = {"kind": "laser_sim_training", "version": 1, "sim": to_dict(sim),
                    "seg": to_dict(config.segmentation), "feat": to_dict(config.features)}
            sets.append(cached_cluster_set(what, build))
    return ClusterSet.concatenate(sets) if sets else None


def training_data(
    config: LaserDetectorConfig,
    training: LaserTrainingConfig,
    positive: Sequence[str | Path] | None = None,
    negative: Sequence[tuple[str | Path, Sequence[str]]] | None = None,
) -> ClusterSet:
    """The real bags (:func:`real_training_data`) and the simulated scanners (:func:`sim_training_data`)."""
    sets = [real_training_data(config, training, positive, negative)]
    sim = sim_training_data(config, training)
    if sim is not None:
        sets.append(sim)
    return ClusterSet.concatenate(sets)


def scanners_of(data: ClusterSet) -> list[str]:
    """The scanners ``data`` was recorded with, as the model's metadata lists them: the real bags' scanner at
    each decimation (``leg_tracker (real, beams x2)``) and every simulated preset (``sick_tim (simulated)``)."""
    out: dict[str, None] = {}
    for s in data.sources:
        head = s.split(":", 1)[0]
        if head in SCANNERS and ":" in s:
            out[f"{head} (simulated)"] = None
        else:
            k = re.search(r"@x(\d+)$", s)
            out["leg_tracker (real)" if k is None else f"leg_tracker (real, beams x{k.group(1)})"] = None
    return sorted(out)


FOLD_BLOCK = 20
"""Scans per block when recordings are too few to fold by recording (:func:`recording_folds`)."""


def recording_folds(data: ClusterSet, n_folds: int, seed: int) -> np.ndarray:
    """Fold (0 .. n_folds - 1) of every cluster: whole recordings dealt at random, a bag's decimated copies with it.

    With fewer than ``2 * n_folds`` recordings (a bag or two given to ``lsn train laser``) the units dealt are
    blocks of :data:`FOLD_BLOCK` consecutive scans of a recording instead (its decimated copies still with it),
    the blocks holding legs and the others dealt separately so that every fold has both.
    """
    recs = sorted({recording_of(s) for s in data.sources})
    rng = np.random.default_rng(seed)
    rec_of_source = np.array([recs.index(recording_of(s)) for s in data.sources], dtype=np.int64)[data.group]
    if len(recs) >= 2 * n_folds:
        uniq, inv = np.unique(rec_of_source, return_inverse=True)
        fold_of_unit = np.empty(uniq.size, dtype=np.int64)
        fold_of_unit[rng.permutation(uniq.size)] = np.arange(uniq.size) % n_folds
        return fold_of_unit[inv]
    # few recordings: blocks of scans, those holding legs and the others dealt separately (every fold gets both)
    uniq, inv = np.unique(rec_of_source * 1_000_000 + data.scan // FOLD_BLOCK, return_inverse=True)
    has_leg = np.zeros(uniq.size, dtype=bool)
    np.logical_or.at(has_leg, inv, data.y == 1)
    fold_of_unit = np.empty(uniq.size, dtype=np.int64)
    for flag in (True, False):
        idx = np.flatnonzero(has_leg == flag)
        fold_of_unit[rng.permutation(idx)] = np.arange(idx.size) % n_folds
    return fold_of_unit[inv]


PERSON_NEEDS = ("width", "occluded_left", "occluded_right")
"""Cluster features the person hypotheses are made from."""


def person_hypotheses(
    data: ClusterSet, scores: np.ndarray, pairing: PairingConfig, radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Person hypotheses of every scan of ``data`` from leg ``scores`` (n_clusters,), labelled by its people.

    Returns
    -------
    X : ndarray of shape (n_hypotheses, len(PERSON_FEATURES))
    y : ndarray of shape (n_hypotheses,), int
        1 where a person of the scan stands within ``radius``.
    """
    names = data.feature_names
    for need in PERSON_NEEDS:
        if need not in names:
            raise InputError(f"person hypotheses need the cluster feature {need!r}; the set has {names}")
    key = data.group.astype(np.int64) * 1_000_000 + data.scan
    order = np.argsort(key, kind="stable")
    uniq, scan_id = np.unique(key[order], return_inverse=True)
    X = data.X[order]
    occ = (X[:, names.index("occluded_left")] > 0) | (X[:, names.index("occluded_right")] > 0)
    hyp = person_candidates(data.centroid[order], np.asarray(scores)[order], X[:, names.index("width")], occ,
                            scan_id, uniq.size, pairing)
    y = np.zeros(len(hyp), dtype=np.int64)
    if len(data.people) and len(hyp):
        pkey = data.people[:, 0].astype(np.int64) * 1_000_000 + data.people[:, 1].astype(np.int64)
        pscan = np.searchsorted(uniq, pkey)
        ok = (pscan < uniq.size) & (uniq[np.minimum(pscan, uniq.size - 1)] == pkey)
        pscan, pxy = pscan[ok], data.people[ok, 2:]
        porder = np.argsort(pscan, kind="stable")
        pscan, pxy = pscan[porder], pxy[porder]
        pb = np.searchsorted(pscan, np.arange(uniq.size + 1))
        per = np.diff(pb)[hyp.scan]
        h = np.repeat(np.arange(len(hyp)), per)
        p = pb[hyp.scan][h] + (np.arange(h.size) - np.repeat(np.cumsum(per) - per, per))
        close = np.hypot(*(hyp.positions[h] - pxy[p]).T) <= radius
        y[np.unique(h[close])] = 1
    return hyp.features, y


def train_detector(
    config: LaserDetectorConfig,
    training: LaserTrainingConfig,
    data: ClusterSet,
    info: dict[str, Any] | None = None,
) -> LaserLegDetector:
    """Train the leg classifier and the person model on ``data`` (see the module docstring for the steps).

    Parameters
    ----------
    config : LaserDetectorConfig
    training : LaserTrainingConfig
    data : ClusterSet
        From :func:`training_data` (or any set whose ``people`` say where people stood).
    info : dict, optional
        Recorded in the model's training metadata besides the data summary and ``training``.
    """
    if np.unique(data.y).size < 2:
        raise InputError("train_detector needs legs and background clusters")
    folds = recording_folds(data, training.folds, training.seed)
    # Step 1: out-of-fold leg scores.
    oof = np.zeros(len(data))
    for f in range(training.folds):
        test = folds == f
        if not test.any() or np.unique(data.y[~test]).size < 2:
            raise InputError(f"fold {f} leaves no legs or no background to train on; use fewer folds or more data")
        clf = LegClassifier(config.classifier, random_state=training.seed).fit(data.X[~test], data.y[~test])
        oof[test] = clf.decision_scores(data.X[test])
        log.info("fold %d: %d clusters scored out of fold", f, int(test.sum()))
    # Step 2: hard negatives of the all-negative recordings.
    all_negative = np.array([bool(NEGATIVE_SOURCE.search(s)) for s in data.sources])[data.group]
    hard = all_negative & (data.y == 0) & (oof >= training.hard_negative_score)
    weight = np.where(hard, training.hard_negative_weight, 1.0)
    # Step 3: person hypotheses from the out-of-fold scores (feature sets without a cluster's width and
    # occlusion pair legs by rule instead).
    pX = py = None
    if all(n in data.feature_names for n in PERSON_NEEDS):
        pX, py = person_hypotheses(data, oof, config.pairing, training.person_radius)
        if np.unique(py).size < 2:
            raise InputError("train_detector: the person hypotheses hold no person or nothing else (no people known?)")
    else:
        log.info("features %s lack %s: no person model, legs pair by rule", config.features.set, PERSON_NEEDS)
    # Step 4: the final models.
    summary = {
        "clusters": len(data), "legs": int(data.y.sum()), "sources": len(data.sources),
        "recordings": len({recording_of(s) for s in data.sources}), "hard_negatives": int(hard.sum()),
        "person_hypotheses": 0 if py is None else int(py.size),
        "person_hypotheses_at_people": 0 if py is None else int(py.sum()),
        "person_features": list(PERSON_FEATURES), "training": to_dict(training),
        "scanners": scanners_of(data),
        "per_source": data.stats,
    }
    det = LaserLegDetector(config, random_state=training.seed)
    return det.fit(data.X, data.y, {**(info or {}), **summary}, sample_weight=weight, person_X=pX, person_y=py)
