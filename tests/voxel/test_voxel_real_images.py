"""The voxel CNN on the real flattened images of voxel/dybedal: the shipped model, a short training, the CLI."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from lsn.cli.voxel import COMMANDS
from lsn.studies import experiment
from lsn.voxel.cnn import VoxelImageClassifier
from lsn.voxel.detector import DEFAULT_MODEL
from lsn.voxel.training import evaluate, list_names, read_labelled_images, read_name_list, split_indices

pytest.importorskip("torch")  # CI installs the cnn extra (.ci/setup), so this always runs there


def _cli(argv: list[str], capsys) -> str:
    import argparse

    verb, target, *rest = argv
    cmd = next(c for c in COMMANDS if c.verb == verb and c.target == target)
    p = argparse.ArgumentParser()
    cmd.add_arguments(p)
    assert cmd.run(p.parse_args(rest)) == 0
    return capsys.readouterr().out


def test_shipped_model_on_held_out_real_images(real_file, capsys):
    folder = real_file("voxel", "dybedal")
    # Every 3rd of the 1,152 images the default model held out (train --holdout 0.1 --seed 0).
    out = json.loads(_cli(["eval", "voxel-images", str(folder), "--heldout", "--every", "3", "--json"], capsys))
    assert out["n_images"] == 384
    assert np.sum(out["confusion_matrix"]) == 384
    # Measured 0.98-0.99 on all 1,152 held-out images; 0.95 leaves room for the subset's variation.
    assert out["accuracy"] >= 0.95
    assert out["human_recall"] >= 0.93 and out["human_precision"] >= 0.93


def test_held_out_split_is_the_same_whatever_the_class_order(real_file):
    folder = real_file("voxel", "dybedal")
    names, labels = list_names(folder)
    a = split_indices(labels, [0.9, 0.1], 0)[1]
    order = np.argsort(-labels, kind="stable")  # Human block first
    b = split_indices(labels[order], [0.9, 0.1], 0)[1]
    assert sorted(names[i] for i in a) == sorted(names[order[i]] for i in b)
    meta = json.loads(DEFAULT_MODEL.with_suffix(".json").read_text())
    assert meta["extra"]["training_data"]["n_images"] == len(names) == 11520


@pytest.mark.slow
def test_three_short_epochs_on_306_real_images_beat_the_majority_class(real_file):
    folder = real_file("voxel", "dybedal")
    names, labels = list_names(folder, read_name_list(folder / "indoor_first_set.txt"))
    tr, te = split_indices(labels, [0.1, 0.05, 0.85], 7)[:2]  # 306 training, 153 test images
    data = read_labelled_images(folder, names)
    model = VoxelImageClassifier.from_preset("native", epochs=3, batch_size=16, seed=0, threads=1)
    model.fit([data.images[i] for i in tr], labels[tr])
    res = evaluate(model, data.subset(te))
    majority = max(np.mean(labels[te]), 1 - np.mean(labels[te]))  # 0.64
    # Measured 0.980 on these 153 (seeds 0, 1, 2; 0.953-0.958 on the other 2,602 images); the majority class: 0.64.
    assert res["accuracy"] >= 0.90 > majority


def test_train_and_eval_commands_round_trip(real_file, tmp_path, capsys):
    folder = real_file("voxel", "dybedal")
    lst = tmp_path / "few.txt"
    names, labels = list_names(folder, read_name_list(folder / "indoor_first_set.txt"))
    pick = split_indices(labels, [0.05, 0.95], 1)[0]
    lst.write_text("\n".join(names[i] for i in pick) + "\n")
    out = _cli(["train", "voxel-images", str(folder), "--out", str(tmp_path / "m"), "--list", str(lst),
                "--epochs", "1", "--threads", "1", "--holdout", "0.2"], capsys)
    assert "wrote" in out and (tmp_path / "m.npz").is_file() and (tmp_path / "m.json").is_file()
    res = json.loads(_cli(["eval", "voxel-images", str(folder), "--model", str(tmp_path / "m.npz"),
                           "--list", str(lst), "--heldout", "--json"], capsys))
    assert res["n_images"] == round(0.2 * len(pick)) == 31
    # the confusion matrix counts the 31 held-out images, and the accuracy is its diagonal share
    cm = np.array(res["confusion_matrix"])
    assert cm.shape == (2, 2) and cm.sum() == 31
    assert res["accuracy"] == pytest.approx(np.trace(cm) / 31)


@pytest.mark.slow
def test_real_images_experiment_quick(real_file, tmp_path):
    env = {**os.environ, "LSN_CACHE_DIR": str(tmp_path / "cache")}  # the per-epoch checkpoints
    out = subprocess.run([sys.executable, str(experiment.experiments_dir() / "voxel_real_images.py"), "--quick",
                          "--out", str(tmp_path)], capture_output=True, text=True, timeout=900, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads((tmp_path / "results.json").read_text())
    assert [(r["set"], r["preset"]) for r in res["runs"]] == [
        ("indoor", "native"), ("indoor", "paper"), ("all", "native"), ("all", "paper")]
    for r in res["runs"]:
        assert np.sum(r["validation"]["confusion_matrix"]) == r["n_val"] > 50
        # early stopping (quick: at most 3 epochs, patience 1) keeps the best epoch's weights: the
        # validation accuracy reported is that epoch's
        assert 1 <= r["best_epoch"] <= r["epochs"] <= 3
        assert r["validation"]["accuracy"] == pytest.approx(r["history"][r["best_epoch"] - 1]["val_accuracy"])
        assert (tmp_path / "cache" / "voxel_real_images" / f"{r['set']}_{r['preset']}_seed0_quick.pt").is_file()
    assert (tmp_path / "summary.csv").is_file() and (tmp_path / "val_accuracy.png").is_file()
