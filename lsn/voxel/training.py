"""The labelled flattened images: reading the Human / NotHuman folders, splits, evaluation.

A folder laid out like ``voxel/dybedal`` holds ``Human/*.jpg`` and ``NotHuman/*.jpg``
(8-bit grey, one flattened cluster each). Labels are the folder names: 1 = Human,
0 = NotHuman (:data:`lsn.voxel.cnn.CLASS_NAMES`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lsn.errors import DataFileError, InputError
from lsn.io.images import list_labelled_images, read_gray_image
from lsn.limits import read_text
from lsn.voxel.cnn import CLASS_NAMES, VoxelImageClassifier, confusion_matrix


@dataclass(frozen=True)
class LabelledImages:
    """Grey images with labels.

    Attributes
    ----------
    images : list of ndarray of shape (h, w), uint8
    labels : ndarray of shape (n,), int64 (1 = Human)
    names : list of str
        ``Human/picXz_1_2.jpg``-style names relative to the folder.
    """

    images: list[np.ndarray]
    labels: np.ndarray
    names: list[str]

    def __len__(self) -> int:
        return len(self.images)

    def subset(self, index: np.ndarray | Sequence[int]) -> LabelledImages:
        """The images at ``index`` (in that order)."""
        idx = np.asarray(index, dtype=np.int64)
        return LabelledImages([self.images[i] for i in idx], self.labels[idx], [self.names[i] for i in idx])


def _read_gray(path: Path) -> np.ndarray:
    """An 8-bit grey image (h, w) uint8 (the files are 8-bit; uint8 keeps 11,520 images small in memory)."""
    return np.rint(read_gray_image(path) * 255.0).astype(np.uint8)


def list_names(folder: str | Path, names: Sequence[str] | None = None) -> tuple[list[str], np.ndarray]:
    """Image names (``Human/x.jpg``) and labels of a folder (or of the listed ``names``), without reading images.

    Every image by default: NotHuman then Human, each sorted by name.
    """
    folder = Path(folder)
    if names is None:
        pairs = list_labelled_images(folder, CLASS_NAMES)
        names = [f"{p.parent.name}/{p.name}" for p, _ in pairs]
    labels = []
    for name in names:
        cls = name.split("/", 1)[0]
        if cls not in CLASS_NAMES:
            raise DataFileError(f"{folder}: image name {name!r} does not start with Human/ or NotHuman/")
        labels.append(CLASS_NAMES.index(cls))
    return list(names), np.asarray(labels, dtype=np.int64)


def read_labelled_images(folder: str | Path, names: Sequence[str] | None = None) -> LabelledImages:
    """Read ``folder/Human`` and ``folder/NotHuman`` (or only the listed ``names``).

    Parameters
    ----------
    folder : path
        A folder with ``Human/`` and ``NotHuman/`` sub-folders of grey images.
    names : sequence of str, optional
        ``Human/x.jpg``-style names to read (e.g. the lines of ``indoor_first_set.txt``);
        default every image, NotHuman then Human, each sorted by name. (:func:`split_indices`
        gives the same split by name whatever the order of the two classes.)
    """
    folder = Path(folder)
    for cls in CLASS_NAMES:
        if not (folder / cls).is_dir():
            raise DataFileError(f"{folder}: no {cls}/ folder (expected {'/, '.join(CLASS_NAMES)}/ sub-folders)")
    names, labels = list_names(folder, names)
    images = []
    for name in names:
        path = folder / name
        if not path.is_file():
            raise DataFileError(f"{path}: listed image not found")
        images.append(_read_gray(path))
    if not images:
        raise DataFileError(f"{folder}: no images in Human/ or NotHuman/")
    return LabelledImages(images, labels, names)


def read_name_list(path: str | Path) -> list[str]:
    """The image names of a list file like ``indoor_first_set.txt`` (one ``Human/x.jpg`` per line)."""
    lines = read_text(path, what="image list").splitlines()  # missing, a folder, too large or not UTF-8: DataFileError
    return [ln.strip() for ln in lines if ln.strip() and not ln.startswith("#")]


def split_indices(
    labels: np.ndarray, fractions: Sequence[float], seed: int
) -> list[np.ndarray]:
    """A stratified random split of ``range(len(labels))`` into parts of the given ``fractions``.

    Each class is shuffled with ``numpy.random.default_rng(seed)`` and cut in the given
    proportions (the paper: 0.6 / 0.3 / 0.1 train / validation / test).
    """
    labels = np.asarray(labels)
    fr = np.asarray(fractions, dtype=np.float64)
    if fr.ndim != 1 or len(fr) < 1 or np.any(fr < 0) or not np.isclose(fr.sum(), 1.0):
        raise InputError(f"fractions must be non-negative and sum to 1, got {list(fractions)}")
    rng = np.random.default_rng(seed)
    parts: list[list[np.ndarray]] = [[] for _ in fr]
    for cls in np.unique(labels):
        idx = rng.permutation(np.nonzero(labels == cls)[0])
        cuts = np.rint(np.cumsum(fr)[:-1] * len(idx)).astype(int)
        for k, chunk in enumerate(np.split(idx, cuts)):
            parts[k].append(chunk)
    return [np.sort(np.concatenate(p)) for p in parts]


def evaluate(model: VoxelImageClassifier, data: LabelledImages) -> dict[str, object]:
    """Accuracy, image count and confusion matrix (rows true, columns predicted, CLASS_NAMES order)."""
    pred = model.predict(data.images)
    cm = confusion_matrix(data.labels, pred)
    tp, fn, fp = int(cm[1, 1]), int(cm[1, 0]), int(cm[0, 1])
    return {
        "accuracy": float(np.mean(pred == data.labels)),
        "n_images": len(data),
        "confusion_matrix": cm.tolist(),
        "class_names": list(CLASS_NAMES),
        "human_recall": tp / (tp + fn) if tp + fn else float("nan"),
        "human_precision": tp / (tp + fp) if tp + fp else float("nan"),
    }
