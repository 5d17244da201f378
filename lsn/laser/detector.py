"""The 2D laser leg and people detector (Aguirre and Garcia-Silvente 2019, with the field's feature sets).

Pipeline per scan (vectorised over a batch of scans):

1. segmentation -- jump-distance clusters of returning beams (:mod:`lsn.laser.segmentation`);
2. features -- one geometric feature vector per cluster (:mod:`lsn.laser.features`);
3. classification -- a leg score per cluster (:mod:`lsn.laser.classifiers`);
4. pairing -- legs into people (:mod:`lsn.laser.people`);
5. over a recording, optionally: people on what never moved in front of a still scanner are dropped
   (:meth:`LaserLegDetector.static_background`, ``detect_batch(..., background=)``).

Scans arrive as :class:`~lsn.scan.LaserScan`, rosbags ``sensor_msgs/msg/LaserScan`` messages
or ``(ranges, angle_min, angle_increment)`` tuples (:func:`lsn.io.inputs.as_scan`).
Everything is in the scan's own frame (x forward, y left).
"""

from __future__ import annotations

import copy
import dataclasses
import logging
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator

from lsn import __version__
from lsn.background import BackgroundConfig, StaticBackground
from lsn.config import field, from_dict, to_dict
from lsn.errors import ConfigError, InputError, ModelFileError, NotFittedError
from lsn.io.detections import DECIMALS, frame_json, person_json, vector_json
from lsn.io.inputs import as_scan
from lsn.laser.classifiers import ClassifierConfig, LegClassifier, load_model_file, save_model_file
from lsn.laser.features import FeatureConfig, compute_features
from lsn.laser.people import (
    PERSON_FEATURES,
    PairingConfig,
    People,
    pair_legs_batch,
    people_from_hypotheses,
    person_candidates,
)
from lsn.laser.segmentation import SegmentationConfig, Segments, segment_scans
from lsn.scan import LaserScan

log = logging.getLogger(__name__)


DEFAULT_MODEL = Path(__file__).resolve().parent.parent / "models" / "laser_default.npz"
PERSON_PREFIX = "person_"  # model-file arrays of the person model

SCAN_BACKGROUND = BackgroundConfig(
    height=(0.0, 1.0),  # the beams lie at z = 0 of the scan frame, the model's "floor frame"
    tol_const=0.05,  # laser range noise is 1-3 cm (a Kinect's 3 cm + 0.006 r^2 stays for the depth camera)
    tol_quad=0.005,
    radius=0.1,  # about each leg of a person (a person is static when all its legs are): a leg's beams, not the
    # robot's own frame beside someone who stands 0.5 m in front of the scanner
    min_frames=50,
    max_count=50,
    min_seconds=5.0,
    still_min_score=0.3,
)
"""The static background of a still laser scanner (:meth:`LaserLegDetector.static_background`): a beam's range is
static once the beam has read it in 50 scans over at least 5 s with nothing farther seen there. Not the depth
camera's 10 frames: a robot that stops behind a person who stops too sees that person on the same beams, and 10
scans are a quarter of a second at 40 Hz (the benchmark bag's followed person, 10 Hz: recall lost 0.9 points with
10 scans over 10 s, 1.2 with 30 over 3 s, none with 50 over 5 s or 100 over 10 s; the shorter, the shorter a
recording may be and still be judged). A person who walked in is never static where they stand (the beams saw
past them before), however long they then stand.

While the scanner is still (half of its beams on static surfaces: none of a moving robot's scans, 99 % of the
positive bags'), people are reported from person score 0.3 instead of the detector's threshold: the false
people a single scan's 0.5 keeps out are mostly static clutter, which the background drops. 0.3 is the lowest
threshold whose false people stay within 0.2 a scan on every simulated scanner preset in validation rooms
(seeds 70,000+, still scanner at 10 Hz for 30 s, with walkers and empty; 0.2 gave 0.26 beside the walkers of
one preset)."""

_Trig = dict[tuple[int, float, float], tuple[np.ndarray, np.ndarray]]  # cos, sin of the beams by scan geometry


def apply_background(background: StaticBackground, scans: Sequence[LaserScan],
                     detections: Sequence[LaserDetection], min_score: float) -> list[LaserDetection]:
    """``detections`` of ``scans`` (in recording order) without the people on what never moved: each scan updates
    ``background`` (:meth:`LaserLegDetector.static_background`) first; a person is static when each of its legs is
    (the beams within the background's ``radius`` of the leg), and is then dropped unless it scores ``keep_score``.
    People below ``min_score`` go too, unless the scanner is still (``background.still_``) and they reach the
    background's ``still_min_score``. Legs are left as they are."""
    c = background.config
    out = list(detections)
    trig: _Trig = {}
    for k, (scan, d) in enumerate(zip(scans, out, strict=True)):
        background.update(scan_cloud(scan, trig), None, scan.stamp)  # the scan frame is the background's floor frame
        p = d.people
        if not len(p):
            continue
        static_leg = background.is_static(d.legs)
        static = np.where(p.legs >= 0, static_leg[np.maximum(p.legs, 0)], True).all(axis=1) & (p.legs >= 0).any(axis=1)
        floor = c.still_min_score if background.still_ and c.still_min_score is not None else min_score
        keep = (~static | (p.scores >= c.keep_score)) & (p.scores >= floor)
        background.n_suppressed_ += int(np.count_nonzero(~keep & (p.scores >= floor)))
        if not keep.all():
            out[k] = dataclasses.replace(d, people=People(p.positions[keep], p.scores[keep], p.legs[keep]))
    return out


def scan_cloud(scan: LaserScan, trig: _Trig | None = None) -> np.ndarray:
    """Every beam of ``scan`` as a point (x, y, 0) of the scan frame, NaN for no return; shape (n_beams, 3).

    ``trig`` keeps the beams' cosines and sines by scan geometry between calls (the scans of one recording share it).
    """
    key = (scan.n_beams, float(scan.angle_min), float(scan.angle_increment))
    cs = None if trig is None else trig.get(key)
    if cs is None:
        a = scan.angles()
        cs = (np.cos(a), np.sin(a))
        if trig is not None:
            trig[key] = cs
    r = np.where(scan.valid(), scan.ranges, np.nan)
    out = np.empty((len(r), 3))
    np.multiply(r, cs[0], out=out[:, 0])
    np.multiply(r, cs[1], out=out[:, 1])
    np.multiply(r, 0.0, out=out[:, 2])  # 0, NaN for no return
    return out


@dataclass(frozen=True)
class LaserDetectorConfig:
    """The stages of the laser detector."""

    segmentation: SegmentationConfig = field(
        default_factory=SegmentationConfig, description="how scans are cut into clusters"
    )
    features: FeatureConfig = field(default_factory=FeatureConfig, description="which features describe a cluster")
    classifier: ClassifierConfig = field(default_factory=ClassifierConfig, description="the leg classifier")
    pairing: PairingConfig = field(default_factory=PairingConfig, description="how legs become people")
    person: ClassifierConfig = field(
        default_factory=lambda: ClassifierConfig(n_estimators=50, max_depth=10, min_samples_leaf=20, class_weight="none"),
        description="the person model scoring leg pairs and lone legs (lsn.laser.people; unweighted, so that its "
        "score is a probability)")


@dataclass(frozen=True)
class LaserDetection:
    """What the detector found in one scan (laser frame).

    Attributes
    ----------
    stamp : float
    legs : ndarray of shape (n_legs, 2)
        Centroids of the clusters classified as legs.
    leg_scores : ndarray of shape (n_legs,)
    people : People
    n_clusters : int
        Clusters the segmentation produced in this scan.
    frame_id : str
        The scan's frame (its ROS header's ``frame_id`` when read from a bag).
    """

    stamp: float
    legs: np.ndarray
    leg_scores: np.ndarray
    people: People
    n_clusters: int
    frame_id: str = "laser"

    def to_json(self) -> dict[str, Any]:
        """The scan as one frame of the common JSON form (:func:`lsn.io.detections.frame_json`).

        Positions are 3-D with z = 0: the scan frame is the sensor frame, and the floor frame is
        the scan frame on the floor plane (lsn does not know the scanner's height), so
        ``floor_position`` equals ``position``. Beside ``people`` the frame lists every ``legs``
        entry (``position``, ``score``); each person gives the indices of its legs in that list
        (two for a pair, one for a single leg).
        """
        legs = [{"position": vector_json(_on_floor(p)), "score": round(float(s), DECIMALS)}
                for p, s in zip(self.legs, self.leg_scores)]
        people = [
            person_json(_on_floor(p), _on_floor(p), float(s), legs=[int(i) for i in lg if i >= 0])
            for p, s, lg in zip(self.people.positions, self.people.scores, self.people.legs)
        ]
        return frame_json(self.frame_id, self.stamp, people, legs=legs)


def _on_floor(xy: np.ndarray) -> np.ndarray:
    """x, y of the scan plane as x, y, 0."""
    return np.array([xy[0], xy[1], 0.0])


MAX_RANGE_MIN = 10.0  # m: no laser scanner starts seeing farther away
MAX_MEDIAN_RANGE = 1000.0  # m: returns this far are millimetres


def check_scan(scan: LaserScan) -> LaserScan:
    """``scan`` when its range limits and ranges make sense; :class:`InputError` naming the problem otherwise.

    Refused: limits that leave no beam (``range_min >= range_max``, e.g. swapped), a
    ``range_min`` of more than 10 m or returns whose median is more than 1 km (millimetres, not
    metres). Such scans would otherwise give no legs without a word.
    """
    if not scan.range_min < scan.range_max:
        raise InputError(
            f"scan at {scan.stamp:.3f} s: range limits {scan.range_min:g}..{scan.range_max:g} m leave no beam "
            "(swapped or unset range_min / range_max?)"
        )
    if scan.range_min > MAX_RANGE_MIN:
        raise InputError(
            f"scan at {scan.stamp:.3f} s: range_min {scan.range_min:g} m; expected metres (millimetres? divide by 1000)"
        )
    r = scan.ranges[:: max(1, scan.n_beams // 64)]  # a sample of 64 beams is enough to tell mm from m
    with np.errstate(invalid="ignore"):
        returns = np.count_nonzero((r > 0) & (r < np.inf))
        far = np.count_nonzero((r > MAX_MEDIAN_RANGE) & (r < np.inf))
    if returns and 2 * far > returns:  # the median return is more than 1 km away
        r = r[(r > 0) & (r < np.inf)]
        raise InputError(
            f"scan at {scan.stamp:.3f} s: ranges around {np.median(r):.0f}; expected metres (millimetres? divide by 1000)"
        )
    return scan


def scan_features(
    scans: Sequence[LaserScan], seg_config: SegmentationConfig, feat_config: FeatureConfig
) -> tuple[Segments, np.ndarray]:
    """Segments and feature matrix of a batch of scans with one beam count.

    Returns
    -------
    segments : Segments
    features : ndarray of shape (n_clusters, n_features)
    """
    seg = segment_scans(scans, seg_config)
    return seg, compute_features(seg, feat_config)


def _check_same_model(saved: LaserDetectorConfig, config: LaserDetectorConfig, where: str,
                      error: type[Exception]) -> None:
    """Raise ``error`` when ``config`` cannot run the classifiers fitted with ``saved``: other features, another
    kind of classifier (segmentation, pairing and thresholds may differ)."""
    if config.features != saved.features:
        raise error(f"{where}: trained with features {to_dict(saved.features)}, but the config asks for "
                    f"{to_dict(config.features)}")
    if config.classifier.kind != saved.classifier.kind:
        raise error(f"{where}: holds a {saved.classifier.kind!r} classifier, but the config asks for "
                    f"{config.classifier.kind!r}")


class LaserLegDetector(BaseEstimator):
    """Leg and people detector for 2D laser scans (a scikit-learn estimator: ``get_params``, ``clone``).

    Parameters
    ----------
    config : LaserDetectorConfig
    random_state : int
        Seed of the classifier.

    Attributes
    ----------
    classifier_ : LegClassifier
        Set by :meth:`fit` or :meth:`load`, its compiled trees built then.
    person_classifier_ : LegClassifier or None
        The person model (:data:`lsn.laser.people.PERSON_FEATURES`); None when fitted without person
        hypotheses, and then legs pair by the rule of :func:`lsn.laser.people.pair_legs_batch`.
    feature_names_ : tuple of str
        The feature layout the classifier was trained on.
    training_info_ : dict
        What the classifier was trained on (recorded in saved models).
    lsn_version_ : str or None
        The lsn that trained the classifier.
    """

    def __init__(self, config: LaserDetectorConfig = LaserDetectorConfig(), random_state: int = 0) -> None:
        self.config = config
        self.random_state = random_state

    def __sklearn_is_fitted__(self) -> bool:
        return "classifier_" in vars(self)

    def _check_fitted(self) -> None:
        if "classifier_" not in vars(self):
            raise NotFittedError("LaserLegDetector is not fitted: call fit() or LaserLegDetector.load(path)")

    def fit(
        self,
        X: np.ndarray,
        y: np.ndarray,
        training_info: dict[str, Any] | None = None,
        *,
        sample_weight: np.ndarray | None = None,
        person_X: np.ndarray | None = None,
        person_y: np.ndarray | None = None,
    ) -> LaserLegDetector:
        """Train the leg classifier on cluster features (and the person model on person hypotheses).

        Parameters
        ----------
        X : ndarray of shape (n_clusters, n_features)
            Features computed with ``config.features`` (see :func:`scan_features`).
        y : ndarray of shape (n_clusters,)
            1 for a leg, 0 for background.
        training_info : dict, optional
            JSON-serialisable description of the training data, kept in saved models.
        sample_weight : ndarray of shape (n_clusters,), optional
            Weight of each cluster (e.g. hard negatives counted more).
        person_X : ndarray of shape (n_hypotheses, len(PERSON_FEATURES)), optional
            Person hypotheses (:func:`lsn.laser.people.person_candidates`), best made from out-of-fold leg
            scores; without them the detector pairs legs by rule.
        person_y : ndarray of shape (n_hypotheses,), optional
            1 where a hypothesis lies at a person, else 0.
        """
        cfg = self.config
        names = cfg.features.names
        X = np.asarray(X, dtype=np.float64)
        if X.ndim != 2 or X.shape[1] != len(names):
            raise InputError(f"fit: expected features of shape (n, {len(names)}) for set {cfg.features.set!r}, got {X.shape}")
        self.classifier_ = LegClassifier(cfg.classifier, random_state=self.random_state).fit(X, y, sample_weight)
        self.person_classifier_ = None
        if person_X is not None or person_y is not None:
            if person_X is None or person_y is None:
                raise InputError("fit: person_X and person_y go together")
            person_X = np.asarray(person_X, dtype=np.float64)
            if person_X.ndim != 2 or person_X.shape[1] != len(PERSON_FEATURES):
                raise InputError(f"fit: person_X must have shape (n, {len(PERSON_FEATURES)}), got {person_X.shape}")
            self.person_classifier_ = LegClassifier(cfg.person, random_state=self.random_state).fit(person_X, person_y)
        self.feature_names_ = names
        self.training_info_ = dict(training_info or {})
        self.lsn_version_ = __version__
        return self

    def detect(self, scan: LaserScan | Any) -> LaserDetection:
        """Legs and people of one scan.

        Parameters
        ----------
        scan : LaserScan, sensor_msgs/msg/LaserScan message (rosbags) or tuple (ranges, angle_min, angle_increment)
            See :func:`lsn.io.inputs.as_scan`.
        """
        return self.detect_batch([scan])[0]

    def detect_batch(self, scans: Sequence[LaserScan | Any], *,
                     background: StaticBackground | None = None) -> list[LaserDetection]:
        """Legs and people of every scan (scans are processed in runs of equal beam count).

        Parameters
        ----------
        scans : sequence of LaserScan, sensor_msgs/msg/LaserScan messages or (ranges, angle_min, angle_increment)
        background : StaticBackground, optional
            What never moved in front of a still scanner (:meth:`static_background`): the scans, in recording
            order, update it, and people standing on it are dropped unless they score its ``keep_score``
            (their legs stay in ``legs``); while the scanner is still, people count from its ``still_min_score``.
            Keep passing the same one for the scans that follow. It reads the scans' stamps: scans without
            (tuples, stamp 0) never make anything static.

        Raises
        ------
        InputError
            A scan of another type, or whose range limits or ranges make no sense (:func:`check_scan`).
        """
        self._check_fitted()
        scans = [check_scan(as_scan(s)) for s in scans]
        pairing = self.config.pairing
        low = None if background is None else background.config.still_min_score
        if low is not None and low < pairing.min_score:  # a still scanner's people may score less: keep them for now
            pairing = dataclasses.replace(pairing, min_score=low)
        out: list[LaserDetection] = []
        i = 0
        while i < len(scans):
            j = i + 1
            while j < len(scans) and scans[j].n_beams == scans[i].n_beams:
                j += 1
            out.extend(self._detect_same_geometry(scans[i:j], pairing))
            i = j
        if background is None:
            return out
        return apply_background(background, scans, out, self.config.pairing.min_score)

    @staticmethod
    def static_background(config: BackgroundConfig = SCAN_BACKGROUND) -> StaticBackground:
        """A new background of what never moves in front of a still scanner, for ``detect_batch(..., background=)``.

        A chair's or a table's legs, a post or a wall stub look like a person's legs in every scan; a still
        scanner's sequence tells them apart (:mod:`lsn.background`). A moving robot gets no suppression: the
        model starts again when the beams see farther than their surfaces (a turn), and nothing is static
        before it was seen for ``min_seconds`` (:data:`SCAN_BACKGROUND`).
        """
        return StaticBackground(config)

    def prime_background(self, background: StaticBackground, scans: Iterable[LaserScan | Any]) -> StaticBackground:
        """Show ``background`` a recording's first scans (its first ``min_frames`` and ``min_seconds``) before they
        are detected, so that they are judged as its later scans are; returns ``background``.

        Without this, static clutter is a false person in every scan of the first ``min_seconds``, the time the
        model needs to learn what never moved. Someone who stands still through all of that time is then static
        in those scans too, as they would be afterwards anyway.
        """
        c = background.config
        first = None
        for k, s in enumerate(scans, start=1):
            scan = check_scan(as_scan(s))
            first = scan.stamp if first is None else first
            background.update(scan_cloud(scan), None, scan.stamp)
            elapsed = scan.stamp - first
            if k >= c.min_frames and (elapsed >= c.min_seconds or elapsed <= 0):  # (no stamps: no time to wait for)
                break
        return background

    def _detect_same_geometry(self, scans: Sequence[LaserScan], pairing: PairingConfig) -> list[LaserDetection]:
        cfg = self.config
        # Step 1-2: clusters and their features, for the whole batch at once.
        seg, X = scan_features(scans, cfg.segmentation, cfg.features)
        # Step 3: leg scores.
        scores = self.classifier_.decision_scores(X) if seg.n_clusters else np.zeros(0)
        is_leg = scores >= cfg.classifier.threshold
        cent = seg.centroids()
        occluded = seg.occluded()
        n_clusters = np.bincount(seg.scan, minlength=len(scans))
        if self.person_classifier_ is not None:
            # Step 4: person hypotheses (pairs, lone legs) scored by the person model, the best kept.
            hyp = person_candidates(cent, scores, seg.widths(), occluded, seg.scan, len(scans), pairing)
            p_scores = self.person_classifier_.decision_scores(hyp.features) if len(hyp) else np.zeros(0)
            people, leg_idx, lb = people_from_hypotheses(hyp, p_scores, scores, seg.scan, len(scans), pairing,
                                                         cfg.classifier.threshold)
            return [
                LaserDetection(scan.stamp, cent[leg_idx[a:b]], scores[leg_idx[a:b]], p, int(k), scan.frame_id)
                for scan, a, b, p, k in zip(scans, lb[:-1], lb[1:], people, n_clusters)
            ]
        leg_idx = np.flatnonzero(is_leg)
        leg_scan = seg.scan[leg_idx]
        bounds = np.searchsorted(leg_scan, np.arange(len(scans) + 1))
        # Step 4: pair legs into people (all scans at once).
        people = pair_legs_batch(cent[leg_idx], scores[leg_idx], leg_scan, len(scans), pairing, occluded[leg_idx])
        legs = cent[leg_idx]
        leg_scores = scores[leg_idx]
        return [
            LaserDetection(scan.stamp, legs[a:b], leg_scores[a:b], p, int(k), scan.frame_id)
            for scan, a, b, p, k in zip(scans, bounds[:-1], bounds[1:], people, n_clusters)
        ]

    # ------------------------------------------------------------------ persistence

    def save(self, path: str | Path) -> Path:
        """Write the detector (config, feature layout, classifier arrays, training info) to an ``.npz``."""
        self._check_fitted()
        meta = {
            "detector": "laser",
            "config": to_dict(self.config),
            "feature_names": list(self.feature_names_),
            "n_features": self.classifier_.n_features_,
            "training": self.training_info_,
        }
        arrays = dict(self.classifier_.arrays_)
        if self.person_classifier_ is not None:
            meta["person_features"] = list(PERSON_FEATURES)
            arrays.update({PERSON_PREFIX + k: v for k, v in self.person_classifier_.arrays_.items()})
        return save_model_file(path, arrays, meta)

    def with_config(self, config: LaserDetectorConfig) -> LaserLegDetector:
        """A detector with the same fitted classifiers and other segmentation, pairing or threshold settings.

        Raises
        ------
        InputError
            ``config`` asks for other features or another kind of classifier than the fitted ones.
        """
        self._check_fitted()
        _check_same_model(self.config, config, "with_config", InputError)
        det = copy.copy(self)
        det.config = config
        det.classifier_ = copy.copy(self.classifier_)
        det.classifier_.config = config.classifier
        return det

    @classmethod
    def default(cls, config: LaserDetectorConfig | None = None) -> LaserLegDetector:
        """The model shipped with lsn (trained on the shared leg_tracker bags; its metadata says which)."""
        if not DEFAULT_MODEL.is_file():
            raise ModelFileError(f"{DEFAULT_MODEL}: the default model is missing; make it with `lsn train laser`")
        return cls.load(DEFAULT_MODEL, config)

    @classmethod
    def load(cls, path: str | Path, config: LaserDetectorConfig | None = None) -> LaserLegDetector:
        """Read a saved detector.

        Parameters
        ----------
        path : path of the ``.npz``
        config : LaserDetectorConfig, optional
            Override segmentation/pairing settings; its feature and classifier
            configs must equal the saved ones (else :class:`ModelFileError`).
        """
        arrays, meta = load_model_file(path)
        if meta.get("detector") != "laser":
            raise ModelFileError(f"{path}: a {meta.get('detector')!r} model, not a laser detector")
        try:
            saved = from_dict(LaserDetectorConfig, meta["config"])
        except (ConfigError, KeyError) as exc:
            raise ModelFileError(f"{path}: its config does not load in this lsn version ({exc})") from exc
        raw_names = meta.get("feature_names", [])
        names = tuple(raw_names) if isinstance(raw_names, list) else ()
        n_features = meta.get("n_features")
        if not isinstance(n_features, int) or isinstance(n_features, bool) or n_features != len(names):
            raise ModelFileError(f"{path}: n_features {n_features!r} does not match its {len(names)} feature names")
        if names != saved.features.names:
            raise ModelFileError(f"{path}: feature layout {names} does not match its feature config {saved.features.names}")
        if config is not None:
            _check_same_model(saved, config, str(path), ModelFileError)
        use = config if config is not None else saved
        det = cls(use)
        leg_arrays = {k: v for k, v in arrays.items() if not k.startswith(PERSON_PREFIX)}
        det.classifier_ = LegClassifier.from_arrays(use.classifier, leg_arrays, n_features)
        det.person_classifier_ = None
        if "person_features" in meta:
            if meta["person_features"] != list(PERSON_FEATURES):
                raise ModelFileError(f"{path}: person features {meta['person_features']} are not this lsn's "
                                     f"{list(PERSON_FEATURES)}; retrain with `lsn train laser`")
            person_arrays = {k[len(PERSON_PREFIX):]: v for k, v in arrays.items() if k.startswith(PERSON_PREFIX)}
            det.person_classifier_ = LegClassifier.from_arrays(saved.person, person_arrays, len(PERSON_FEATURES))
        det.feature_names_ = names
        training = meta.get("training", {})
        det.training_info_ = dict(training) if isinstance(training, dict) else {}
        det.lsn_version_ = meta.get("lsn_version")
        return det
