"""Early stopping and per-epoch checkpoints of the voxel CNN (lsn.voxel.cnn.VoxelImageClassifier.fit)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from lsn.errors import ConfigError, DataFileError, InputError
from lsn.voxel.cnn import CnnConfig, TrainConfig, VoxelImageClassifier, checkpoint_history

torch = pytest.importorskip("torch")  # CI installs the cnn extra (.ci/setup), so this always runs there

CNN = CnnConfig(input_size=16, widths=(4, 8))


def _images(n: int, seed: int, flip: bool = False) -> tuple[list[np.ndarray], np.ndarray]:
    """Tall bright bars (label 1) and wide dim blocks (label 0); ``flip`` swaps the labels."""
    rng = np.random.default_rng(seed)
    imgs, y = [], []
    for i in range(n):
        lab = i % 2
        a = rng.random((20, 8 if lab else 20)) * 0.3
        a[:, 2:5] += 0.6 * lab
        imgs.append(np.clip(a, 0, 1))
        y.append(lab ^ int(flip))
    return imgs, np.array(y)


def _clf(**train) -> VoxelImageClassifier:
    cfg = TrainConfig(batch_size=16, threads=1, schedule="plateau", lr_patience=1, augment=False)
    return VoxelImageClassifier(CNN, dataclasses.replace(cfg, **train), show_progress=False)


def _val_loss(model: VoxelImageClassifier, images: list[np.ndarray], y: np.ndarray) -> float:
    p = model.predict_proba(images)
    return float(-np.mean(np.log(np.clip(p[np.arange(len(y)), y], 1e-12, None))))


def test_resumed_run_gives_the_weights_of_an_uninterrupted_one(tmp_path):
    X, y = _images(64, 0)
    V, vy = _images(32, 1)
    whole = _clf(epochs=4).fit(X, y, (V, vy))
    _clf(epochs=2).fit(X, y, (V, vy), checkpoint=tmp_path / "c.pt")  # "interrupted" after epoch 2
    resumed = _clf(epochs=4).fit(X, y, (V, vy), checkpoint=tmp_path / "c.pt")
    assert [h["epoch"] for h in resumed.history_] == [1, 2, 3, 4]
    a, b = whole.network_.state_dict(), resumed.network_.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert [h["val_loss"] for h in resumed.history_] == [h["val_loss"] for h in whole.history_]


def test_checkpoint_of_other_images_is_not_resumed(tmp_path):
    X, y = _images(64, 0)
    V, vy = _images(32, 1)
    _clf(epochs=2).fit(X, y, (V, vy), checkpoint=tmp_path / "c.pt")
    X2, y2 = _images(64, 5)
    fresh = _clf(epochs=3).fit(X2, y2, (V, vy))
    other = _clf(epochs=3).fit(X2, y2, (V, vy), checkpoint=tmp_path / "c.pt")
    assert [h["loss"] for h in other.history_] == [h["loss"] for h in fresh.history_]


def test_early_stopping_keeps_the_best_epoch():
    # validation labels are the opposite of the training labels: the better the net learns, the worse
    # its validation loss, so the loss rises after the first epoch or two and the run stops early
    X, y = _images(64, 0)
    V, vy = _images(32, 1, flip=True)
    model = _clf(epochs=30, patience=2, learning_rate=0.05).fit(X, y, (V, vy))
    losses = [h["val_loss"] for h in model.history_]
    best = int(np.argmin(losses)) + 1
    assert model.stopped_early_ and model.best_epoch_ == best
    assert len(model.history_) == best + 2 < 30
    assert _val_loss(model, V, vy) == pytest.approx(losses[best - 1], rel=1e-5)  # the best epoch's weights


def test_early_stopping_needs_validation_and_sane_settings():
    X, y = _images(16, 0)
    with pytest.raises(InputError, match="validation"):
        _clf(epochs=2, patience=1).fit(X, y)
    with pytest.raises(ConfigError):
        TrainConfig(patience=-1)
    with pytest.raises(ConfigError):
        TrainConfig(schedule="step")


def test_checkpoint_history_reports_how_far_a_run_got(tmp_path):
    X, y = _images(32, 0)
    V, vy = _images(16, 1)
    model = _clf(epochs=2).fit(X, y, (V, vy), checkpoint=tmp_path / "c.pt")
    hist = checkpoint_history(tmp_path / "c.pt")
    assert [h["epoch"] for h in hist] == [1, 2]
    assert [h["val_accuracy"] for h in hist] == [h["val_accuracy"] for h in model.history_]
    (tmp_path / "x.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(DataFileError, match="not a voxel CNN training checkpoint"):
        checkpoint_history(tmp_path / "x.pt")
