"""Configuration of the RGB-D local-surface-normal detector: the stage configs composed.

The defaults are the paper's parameters (3 cm voxels, 25 cm layers, 2 x 3 cm clustering
threshold, ROI 0.5-5 m, at least 3 clusters per person) with the fast neighbourhoods (3x3x3
voxel-block normals and 26-neighbour clustering), the ROI starting 5 cm above the floor (the
floor is a quarter of a frame: leaving it out takes a third off the later stages' time, and a
foot is no longer one cluster with the whole floor), the additional
statistical features (they raised the held-out detection rates at equal false positives),
a person-width check (a person's widest cluster is at least 15 cm wide: removed the one false
positive left on the real people-free clouds, a 7 cm wide pole), a person-height check (top at
least 1.0 m: half of the held-out false positives were lower, 1 % of the people) and the
side-by-side-safe "chain" assembly (horizontal links up to 0.55 m, at most one skipped layer)
whose clusters are at most 0.8 m wide (a layer cluster holding two people side by side stays
out of both chains: merged pairs 27 % -> 3 %; a sitter merged with the chair back is ~0.7 m),
and whose links may cross one extra layer lying under such a too-wide cluster (two people whose
torsos touch: each chain bridges the layers they share; held-out standing +1.6 points), and which
takes a chain of two clusters when both score >= 0.85 and the top one is head-like (<= 0.25 m wide,
<= 0.8 of the width below: a sitter whose thighs and hips are one cluster with the seat; held-out
sitting 79.3 -> 83.5 %, occluded 94.0 -> 96.0 %, same false positives; dropped only within 0.45 m of a
longer chain: held-out standing 94.1 -> 94.9 %), and in which a chain of five or more clusters may
miss two layers (hips and waist scored low; groups of 3-6 95.2 -> 95.6 %). Clusters
wider than 0.45 m are cut between the narrower clusters one or two layers above and below them
(two people shoulder to shoulder: their legs and heads apart, hips to shoulders one cluster), and a
narrow chain half hidden beside a nearer person cluster is spared the person-width check (a person
behind another seen as a strip); simulated touching pairs both found 82 -> 93 %, groups of 3-6 92 -> 95 % of the people (issue 12, `lsn eval rgbd --category none --groups 60`).
Beyond about 4 m a Kinect's depth planes lie farther apart than the 26-neighbourhood reaches, so
the voxels whose depth step exceeds 4.6 cm (``KINECT_V1_DEPTH_STEP``, 4.0-5 m) take their normals
over their 5x5x5 block and link up to 1.3 depth steps in the clustering (``range_step`` of the
normals and the clustering): a person there was a stack of sensor-facing slivers the forest scored
0.2-0.5 (a lone person 4.6 m from a level camera found 2 of 12 times, now 11 of 12; composite
real-office standing 79.6 -> 98.1 %, held-out sitting 83.5 -> 86.8 %; issue 12).
``pipelines/rgbd_paper.toml`` restores the paper's k-nearest-neighbour normals, radius
clustering, the 0-2 m ROI, base descriptor and 2-NN assembly, without the checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from lsn.config import field
from lsn.errors import InputError
from lsn.rgbd.assembly import AssemblyConfig
from lsn.rgbd.clustering import ClusteringConfig
from lsn.rgbd.features import FeatureConfig
from lsn.rgbd.floor import FloorConfig
from lsn.rgbd.forest import ForestConfig
from lsn.rgbd.layering import LayeringConfig
from lsn.rgbd.normals import NormalsConfig
from lsn.rgbd.roi import RoiConfig
from lsn.voxel_grid import VoxelConfig

# Sections whose settings change the features a model was trained on: a model file and a
# pipeline must agree on them.
# The neighbourhood methods ("knn" / "open3d" / "grid" normals, "radius" / "grid" clustering)
# are implementation choices that give (nearly) the same normals and clusters, so they may
# differ between a model and a pipeline; every other setting of these sections must agree.
# Depth step of a Kinect v1 per squared metre of depth: disparity steps of 1/8 px, focal length
# 580 px, baseline 7.5 cm (Khoshelham and Elberink 2012): 0.125 / (580 * 0.075) m^-1.
KINECT_V1_DEPTH_STEP = 0.125 / (580.0 * 0.075)

# The default region of interest starts this high (m), not at 0 as in the paper: the floor's
# points (a quarter of a frame) then never reach the later stages, and a foot is no longer
# one cluster with the whole floor. A Kinect v1's floor lies within +-2 cm up to 5 m.
FLOOR_BAND = 0.05

# Bounds on the settings that size the detector's arrays (checked by SurfaceNormalConfig): a
# pipeline file cannot make one frame allocate gigabytes (a person is 2 m tall; the paper's
# layers are 25 cm, its voxels 3 cm, its clustering radius 6 cm).
MAX_LAYERS = 200
MIN_VOXEL_SIZE = 0.001
MAX_CLUSTER_RADIUS = 1.0
MAX_NEIGHBOURS = 200
MAX_BINS = 1000
MAX_HYPOTHESES = 20_000

# The input's pixel stride is one of them: every second row and column leaves half the points in a far
# voxel, and the shipped model (trained on full frames) then found 2-4 people in the people-free office1.
FEATURE_SECTIONS: tuple[str, ...] = ("input", "voxel", "normals", "layering", "clustering", "features")
# The cluster split of clustering (split_*) only cuts clusters too wide to be one person part into
# parts a model already knows: a model trained without it works with it and the other way round.
INTERCHANGEABLE: tuple[str, ...] = (
    "max_coordinate", "threads", "method",
    "split_width", "split_max_width", "split_min_part", "split_min_notch", "split_anchors", "split_anchor_gap",
    "split_anchor_size", "split_notch", "split_propagate", "split_propagate_gap", "split_propagate_min_layer",
    "split_oblique_min_layer",
)


@dataclass(frozen=True)
class InputConfig:
    """What the detector does with the cloud before the stages."""

    pixel_stride: int = field(1, description="keep every n-th row and column of an organised (h, w, 3) cloud (1: all)")
    max_coordinate: float = field(20.0, description="median |coordinate| above this (m) means the cloud is not in metres")
    threads: int = field(
        2, description="threads of one frame: the ROI splits a large cloud in two, the normals run beside the clustering (1: none)"
    )

    def __post_init__(self) -> None:
        if self.threads < 1:
            raise InputError(f"InputConfig.threads must be >= 1, got {self.threads}")
        if self.pixel_stride < 1:
            raise InputError(f"InputConfig.pixel_stride must be >= 1, got {self.pixel_stride}")


@dataclass(frozen=True)
class DecisionConfig:
    """Turning cluster probabilities into people; labelling clusters for training."""

    threshold: float = field(
        0.6, description="a cluster is 'person' when its forest probability is at least this (0.6: held-out false positives 0.15 -> 0.10 a frame)"
    )
    min_person_height: float = field(
        1.0, description="a person's highest point must be at least this high (m); the 1st percentile of held-out people is 1.08 m"
    )
    min_separation: float = field(
        0.3,
        description="two people closer than this on the floor (m) are one: the one of fewer clusters is dropped "
        "(a leg or half a torso chained beside its body); 0: keep both",
    )
    side_by_side_layers: int = field(
        3,
        description="two people closer than min_separation are both kept when both reach side_by_side_height and, in "
        "at least this many layers that both hold, their clusters lie side_by_side_spacing apart (the median over those "
        "layers): two neighbours touching, not one body chained twice (its parts are in different layers, or side by "
        "side closer than that); 0: off",
    )
    side_by_side_spacing: float = field(
        0.25, description="how far apart (m, median over the shared layers) the clusters of two such neighbours lie"
    )
    side_by_side_height: float = field(
        1.55, description="how high (m) the tops of both such neighbours must reach (an adult's head): a chain of legs "
        "and hips beside its own upper body, or of an arm and shoulder of a walker seen from the side (1.45-1.5 m), does not"
    )
    max_cluster_width: float = field(
        0.8, description="clusters wider than this (m) are not person parts (two people side by side in one cluster); 0: no limit"
    )
    min_person_width: float = field(
        0.15, description="a person's widest cluster must be at least this wide (m); thin poles and edges are not people"
    )
    width_unless_hidden: bool = field(
        True,
        description="min_person_width spares a chain at least half of whose clusters have a nearer person cluster of their "
        "layer beside them (a person seen as a strip beside the neighbour in front)",
    )
    goes_on_above: float = field(
        0.6,
        description="a person whose top reaches the ROI's max_height is dropped when the cloud goes on above the "
        "clusters of its top two layers, within goes_on_radius of each, in every 10 cm up to this far above max_height "
        "(m): a door frame, a shelf or a pillar rising through the ROI, the chain itself (a standing reach is 1.3 times "
        "the height: a 1.95 m person's raised hand ends by 2.5 m; a hand reaching up a wall is not above the head); "
        "0: off",
    )
    goes_on_radius: float = field(0.15, description="how far (m, horizontally) from the centres of the top two layers' "
                                  "clusters the points above them are looked for")
    label_purity: float = field(0.8, description="training: a cluster is positive (negative) when at least this fraction of its points is (is not) a person")

    def __post_init__(self) -> None:
        if not 0.0 <= self.threshold <= 1.0:
            raise InputError(f"DecisionConfig.threshold must be in [0, 1], got {self.threshold}")
        if self.min_separation < 0:
            raise InputError(f"DecisionConfig.min_separation must be >= 0, got {self.min_separation}")
        if self.side_by_side_layers < 0 or self.side_by_side_spacing < 0:
            raise InputError("DecisionConfig: side_by_side_layers and side_by_side_spacing must be >= 0, got "
                             f"{self.side_by_side_layers}, {self.side_by_side_spacing}")
        if not (0.0 <= self.goes_on_above <= 5.0 and 0.0 < self.goes_on_radius <= 2.0):
            raise InputError(f"DecisionConfig: goes_on_above must lie in [0, 5] m and goes_on_radius in (0, 2] m, got "
                             f"{self.goes_on_above}, {self.goes_on_radius}")
        if not 0.5 < self.label_purity <= 1.0:
            raise InputError(f"DecisionConfig.label_purity must be in (0.5, 1], got {self.label_purity}")


@dataclass(frozen=True)
class SurfaceNormalConfig:
    """The whole pipeline of :class:`lsn.rgbd.detector.SurfaceNormalDetector`."""

    input: InputConfig = field(default_factory=InputConfig, description="input decimation and unit check")
    floor: FloorConfig = field(default_factory=FloorConfig, description="automatic floor estimation")
    roi: RoiConfig = field(
        default_factory=lambda: RoiConfig(min_height=FLOOR_BAND),
        description="region of interest (from 5 cm up: the floor itself is left out)",
    )
    voxel: VoxelConfig = field(default_factory=VoxelConfig, description="voxel-grid subsampling")
    normals: NormalsConfig = field(
        default_factory=lambda: NormalsConfig(method="grid", range_step=KINECT_V1_DEPTH_STEP), description="local surface normals"
    )
    layering: LayeringConfig = field(default_factory=LayeringConfig, description="top-down layering")
    clustering: ClusteringConfig = field(
        default_factory=lambda: ClusteringConfig(method="grid", range_step=KINECT_V1_DEPTH_STEP),
        description="Euclidean clustering per layer",
    )
    features: FeatureConfig = field(default_factory=lambda: FeatureConfig(extra=True), description="cluster descriptor")
    forest: ForestConfig = field(default_factory=ForestConfig, description="random forest")
    decision: DecisionConfig = field(default_factory=DecisionConfig, description="cluster decision and input checks")
    assembly: AssemblyConfig = field(default_factory=AssemblyConfig, description="bottom-up assembly into people")

    def __post_init__(self) -> None:
        # the settings that size the arrays of a frame, within bounds (MAX_LAYERS ...)
        roi, sh = self.roi, self.layering.slice_height
        if not (math.isfinite(roi.min_height) and math.isfinite(roi.max_height)):
            raise InputError(f"roi: min_height and max_height must be finite, got {roi.min_height}, {roi.max_height}")
        layers = (roi.max_height - roi.min_height) / sh
        if not layers <= MAX_LAYERS:
            raise InputError(
                f"roi {roi.min_height:g}..{roi.max_height:g} m in layers of {sh:g} m is {layers:.3g} layers, "
                f"more than {MAX_LAYERS} (a person is about 2 m tall)"
            )
        if not self.voxel.size >= MIN_VOXEL_SIZE:
            raise InputError(f"voxel.size must be at least {MIN_VOXEL_SIZE} m, got {self.voxel.size}")
        if not self.clustering.threshold <= MAX_CLUSTER_RADIUS:
            raise InputError(f"clustering.threshold must be at most {MAX_CLUSTER_RADIUS} m, got {self.clustering.threshold}")
        if self.normals.k > MAX_NEIGHBOURS or self.assembly.neighbours > MAX_NEIGHBOURS:
            raise InputError(f"normals.k and assembly.neighbours must be at most {MAX_NEIGHBOURS}")
        if self.features.bins > MAX_BINS:
            raise InputError(f"features.bins must be at most {MAX_BINS}, got {self.features.bins}")
        if self.floor.n_hypotheses > MAX_HYPOTHESES:
            raise InputError(f"floor.n_hypotheses must be at most {MAX_HYPOTHESES}, got {self.floor.n_hypotheses}")
        if self.assembly.max_layer_gap > MAX_LAYERS or self.assembly.bridge_layers > MAX_LAYERS:
            raise InputError(f"assembly.max_layer_gap and bridge_layers must be at most {MAX_LAYERS}")
