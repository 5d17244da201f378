"""The 2D laser leg and people detector (Aguirre and Garcia-Silvente 2019, with the field's feature sets).

Stages, one module each:

* :mod:`lsn.laser.segmentation` -- jump-distance clusters (fixed or range-adaptive threshold);
* :mod:`lsn.laser.features` -- the paper's, Arras et al.'s and leg_tracker's feature sets;
* :mod:`lsn.laser.classifiers` -- random forest, C4.5-like tree, MLP, AdaBoost; code-free model files;
* :mod:`lsn.laser.people` -- legs paired into people;
* :mod:`lsn.laser.detector` -- :class:`~lsn.laser.detector.LaserLegDetector`, the four stages in order.

Data and studies: :mod:`lsn.laser.data` (labelled clusters of the leg_tracker bags),
:mod:`lsn.studies.laser_sim` (simulated recordings with true labels and a camera),
:mod:`lsn.laser.labelling` (automatic labels from camera person masks),
:mod:`lsn.studies.laser_evaluation`, :mod:`lsn.cli.bench_laser`, :mod:`lsn.sim.analytic_laser` (exact 2D ray
casting of circles and segments, for tests). CLI: :mod:`lsn.cli.laser`.

>>> det = LaserLegDetector.default()          # the shipped model (lsn/models/laser_default.npz)
>>> detection = det.detect(scan)            # legs (n, 2), leg_scores, people.positions / .scores
"""

from lsn.laser.detector import LaserDetection, LaserDetectorConfig, LaserLegDetector

__all__ = ["LaserDetection", "LaserDetectorConfig", "LaserLegDetector"]
