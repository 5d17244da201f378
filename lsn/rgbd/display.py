"""Top and side views of a detection result: points coloured by layer / cluster, people boxed."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lsn.rgbd.detector import Detection, SurfaceNormalDetector


@dataclass
class DetectionDisplay:
    """What to draw, in the floor frame (z up).

    Attributes
    ----------
    points : ndarray of shape (m, 3)
        Voxel centroids inside the ROI.
    cluster : ndarray of shape (m,)
        Cluster of each voxel (-1 none).
    layer : ndarray of shape (m,)
    people : list of (box_min, box_max) floor-frame boxes of the detected people
    """

    points: np.ndarray
    cluster: np.ndarray
    layer: np.ndarray
    people: list[tuple[np.ndarray, np.ndarray]]

    @classmethod
    def from_detector(
        cls, detector: SurfaceNormalDetector, cloud: np.ndarray, people: list[Detection], pose: np.ndarray | None = None
    ) -> DetectionDisplay:
        """Re-run the segmentation of ``cloud`` (pose from the last detection's floor frame or ``pose``)."""
        if pose is None:
            pose = detector.last_pose_
        seg = detector.segment(cloud, pose)
        boxes = []
        for p in people:
            if p.cluster_ids is None:
                continue
            pts = seg.kept[np.isin(seg.labels[seg.voxels.inverse], p.cluster_ids)]
            if len(pts):
                boxes.append((pts.min(axis=0), pts.max(axis=0)))
        return cls(seg.voxels.centroids, seg.labels, seg.layers, boxes)

    def plot(self, axes: Any = None) -> Any:
        """Draw on two matplotlib axes (top view, side view); returns them (the caller's backend is kept)."""
        import matplotlib.pyplot as plt
        from matplotlib.patches import Rectangle

        if axes is None:
            _, axes = plt.subplots(1, 2, figsize=(13, 5.5))
        top, side = axes
        colour = np.where(self.cluster >= 0, self.cluster % 20, -1)
        bg = colour < 0
        for ax, (a, b), title in ((top, (0, 1), "top view (floor frame)"), (side, (0, 2), "side view")):
            ax.scatter(self.points[bg, a], self.points[bg, b], s=0.3, c="0.75")
            ax.scatter(self.points[~bg, a], self.points[~bg, b], s=0.6, c=colour[~bg], cmap="tab20", vmin=0, vmax=19)
            for lo, hi in self.people:
                ax.add_patch(Rectangle((lo[a], lo[b]), hi[a] - lo[a], hi[b] - lo[b], fill=False, ec="red", lw=1.5))
            ax.set_aspect("equal")
            ax.set_title(title)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)" if b == 1 else "z (m)")
        top.set_title(f"top view (floor frame): {len(self.people)} people")
        return axes

    def save(self, path: str | Path) -> None:
        """Plot and write a PNG."""
        import matplotlib.pyplot as plt

        axes = self.plot()
        fig = axes[0].figure
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
