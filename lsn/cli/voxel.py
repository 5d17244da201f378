"""CLI commands of the voxel CNN detector.

* ``lsn train voxel-images DIR --out MODEL``: train the classifier on Human/ NotHuman/ images;
* ``lsn eval voxel-images --model MODEL DIR [--json]``: accuracy and confusion matrix;
* ``lsn detect voxel (SEQUENCE.npz | DIR | --simulate N)``: people in a multi-sensor sequence
  (DIR: a folder written by ``lsn simulate --sensor multi``);
* ``lsn bench voxel [--json]``: speed of merge, cluster, flatten, classify.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from lsn.cli import Command, int_between, non_negative_int, positive_int
from lsn.config import pipeline_names, to_dict
from lsn.errors import DataFileError, InputError

if TYPE_CHECKING:
    import numpy as np

    from lsn.voxel.detector import VoxelCnnDetector

# What --help lists (lsn.voxel.cnn.PRESETS, whose import would load scipy); from_preset checks the
# name, and tests/core/test_cli_forms.py keeps the two equal.
PRESET_HELP = "native (the default: 48x48 grey, one pixel per voxel) or paper (224x224x3 stretched)"


def _names(list_file: Path | None) -> list[str] | None:
    from lsn.voxel.training import read_name_list

    return read_name_list(list_file) if list_file is not None else None


def _add_train(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", type=Path, help="folder with Human/ and NotHuman/ grey images")
    p.add_argument("--out", type=Path, required=True, help="model path (MODEL.npz and MODEL.json are written)")
    p.add_argument("--preset", default="native", metavar="NAME", help=f"network preset: {PRESET_HELP}")
    p.add_argument("--epochs", type=positive_int, default=None, help="epochs (default: the preset's)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of initialisation, shuffling, augmentation and split")
    p.add_argument("--list", type=Path, default=None, help="train only on the images of this list file")
    p.add_argument("--threads", type=non_negative_int, default=0, help="torch CPU threads (0: torch's default)")
    p.add_argument("--overwrite", action="store_true", help="replace the model files of --out if they exist")
    p.add_argument("--holdout", type=float, default=0.0,
                   help="hold out this stratified fraction (seeded) for `eval --heldout` (default 0)")
    p.add_argument("--validation", type=float, default=0.0,
                   help="validate on this stratified fraction (seeded) of the training images after every epoch "
                        "(default 0: none)")
    p.add_argument("--patience", type=non_negative_int, default=0,
                   help="early stopping (needs --validation): lr / 10 after 2 epochs without a lower validation "
                        "loss, stop after this many, keep the best epoch; --epochs is then the bound (default 0: off)")
    p.add_argument("--checkpoint", type=Path, default=None,
                   help="write the training state here after every epoch and resume from it when it exists "
                        "(same images and settings)")
    p.add_argument("--sim-frames", type=int_between(0, 100000), default=0, metavar="N",
                   help="add the labelled candidates of N simulated rooms to the training images (furniture, walls "
                        "and people under a ceiling rig: lsn.studies.voxel_training; default 0: the folder's images only)")
    p.add_argument("--sim-seed", type=non_negative_int, default=5000, help="seed of the simulated rooms (default 5000)")


def _split_for(labels: np.ndarray, holdout: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    import numpy as np  # lazy: keeps lsn --help fast

    from lsn.voxel.training import split_indices

    if not 0.0 <= holdout < 1.0:
        raise InputError(f"--holdout must be in [0, 1), got {holdout}")
    if holdout == 0.0:
        return np.arange(len(labels)), np.zeros(0, dtype=np.int64)
    train, held = split_indices(labels, [1.0 - holdout, holdout], seed)
    return train, held


def _run_train(args: argparse.Namespace) -> int:
    from lsn.cli.output import check_file
    from lsn.voxel.cnn import VoxelImageClassifier, model_paths
    from lsn.voxel.detector import VoxelCnnDetector
    from lsn.voxel.training import read_labelled_images, split_indices

    for path in model_paths(args.out):  # both files of the model, before the training
        check_file(path, overwrite=args.overwrite)
    if args.patience and not args.validation:
        raise InputError("--patience needs --validation (early stopping watches the validation loss)")
    if not 0.0 <= args.validation < 1.0:
        raise InputError(f"--validation must be in [0, 1), got {args.validation}")
    overrides = {"seed": args.seed, "threads": args.threads} | ({"epochs": args.epochs} if args.epochs is not None else {})
    if args.patience:
        overrides |= {"schedule": "plateau", "patience": args.patience} | ({} if args.epochs else {"epochs": 100})
    clf = VoxelImageClassifier.from_preset(args.preset, **overrides)  # first: a wrong --preset says so at once
    data = read_labelled_images(args.folder, _names(args.list))
    train_i, _ = _split_for(data.labels, args.holdout, args.seed)
    tr = data.subset(train_i)
    validation = None
    if args.validation:
        fit_i, val_i = split_indices(tr.labels, [1.0 - args.validation, args.validation], args.seed)
        va, tr = tr.subset(val_i), tr.subset(fit_i)
        validation = (va.images, va.labels)
    images, labels, simulated = list(tr.images), tr.labels, None
    if args.sim_frames:
        import numpy as np  # lazy: keeps lsn --help fast

        from lsn.studies.voxel_training import simulated_images

        sim = simulated_images(args.sim_frames, args.sim_seed)
        images, labels = images + sim.images, np.concatenate([labels, sim.labels])
        simulated = sim.stats | {"n_images": len(sim.images), "n_human_images": int(sim.labels.sum())}
    clf.fit(images, labels, validation=validation, checkpoint=args.checkpoint)
    det = VoxelCnnDetector.from_classifier(clf)
    path = det.classifier_.save(
        args.out,
        extra={
            "detector_config": to_dict(det.config),
            "training_data": {
                "folder": args.folder.name, "list": args.list.name if args.list else None,
                "n_images": len(data), "holdout": args.holdout, "split_seed": args.seed, "n_train": len(tr),
                "validation": args.validation, "epochs_run": len(clf.history_), "best_epoch": clf.best_epoch_,
                "simulated": simulated,
            },
        },
    )
    last = clf.history_[-1]
    val_text = f", validation accuracy {clf.history_[clf.best_epoch_ - 1]['val_accuracy']:.4f} at epoch {clf.best_epoch_}" \
        if "val_accuracy" in last else ""
    print(f"trained {args.preset} on {len(images)} images in {clf.train_seconds_:.1f} s, {len(clf.history_)} epochs "
          f"(final train accuracy {last['train_accuracy']:.4f}{val_text}); wrote {path}")
    return 0


def _add_eval(p: argparse.ArgumentParser) -> None:
    p.add_argument("folder", type=Path, help="folder with Human/ and NotHuman/ grey images")
    p.add_argument("--model", type=Path, default=None, help="model path (default: the shipped lsn/models/voxel_default)")
    p.add_argument("--list", type=Path, default=None, help="evaluate only the images of this list file")
    p.add_argument("--heldout", action="store_true",
                   help="evaluate only the images the model held out in training (train --holdout)")
    p.add_argument("--every", type=positive_int, default=1, help="evaluate every k-th image only (a quick check)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _run_eval(args: argparse.Namespace) -> int:
    from lsn.voxel.cnn import VoxelImageClassifier
    from lsn.voxel.detector import DEFAULT_MODEL
    from lsn.voxel.training import evaluate, list_names, read_labelled_images

    clf = VoxelImageClassifier.load(args.model or DEFAULT_MODEL)
    names, labels = list_names(args.folder, _names(args.list))
    if args.heldout:
        td = clf.metadata_.get("extra", {}).get("training_data")
        if not td or not td.get("holdout"):
            raise InputError("--heldout: this model records no held-out split (trained without --holdout)")
        if td["n_images"] != len(names):
            raise DataFileError(
                f"{args.folder}: {len(names)} images but the model was trained from a set of {td['n_images']}; "
                "--heldout needs the same folder (and --list)"
            )
        _, held = _split_for(labels, float(td["holdout"]), int(td["split_seed"]))
        names = [names[i] for i in held[:: max(1, args.every)]]
    elif args.every > 1:
        names = names[:: args.every]
    res = evaluate(clf, read_labelled_images(args.folder, names))
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        cm = res["confusion_matrix"]
        print(f"accuracy {res['accuracy']:.4f} on {res['n_images']} images")
        print(f"confusion (rows true, columns predicted; NotHuman, Human): {cm}")
    return 0


def _add_detect(p: argparse.ArgumentParser) -> None:
    p.add_argument("sequence", type=Path, nargs="?", default=None, metavar="SEQUENCE",
                   help="a .npz multi-sensor sequence, or the folder `lsn simulate --sensor multi` writes")
    p.add_argument("--simulate", type=int_between(0, 50), default=0, metavar="N",
                   help="instead, simulate N frames (lsn.sim) of six ceiling Kinect v2 over a furnished 10 x 10 m lab")
    p.add_argument("--max-people", type=int_between(0, 20), default=4, help="people per simulated frame, 0..this")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the simulation")
    p.add_argument("--model", type=Path, default=None, help="model path (default: the shipped one)")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help=f"detector config: a name in pipelines/ ({', '.join(pipeline_names('voxel_'))}) or a .toml file")
    p.add_argument("--json", action="store_true", help="one JSON frame per line (README: Output schema)")


def _load_detector(model: Path | None, pipeline: str | None) -> VoxelCnnDetector:
    from lsn.config import load_toml, pipeline_path
    from lsn.voxel.detector import DEFAULT_MODEL, VoxelCnnDetector, VoxelDetectorConfig  # lazy: keeps lsn --help fast

    det = VoxelCnnDetector.load(model or DEFAULT_MODEL)
    if pipeline is not None:
        det.config = load_toml(VoxelDetectorConfig, pipeline_path(pipeline, prefix="voxel_"))
    return det


def _run_detect(args: argparse.Namespace) -> int:
    from lsn.io.detections import frame_json  # lazy: keeps lsn --help fast
    from lsn.io.sequence import load_sequence

    if (args.sequence is None) == (args.simulate <= 0):
        raise InputError("give either a SEQUENCE (.npz, or a folder of `lsn simulate --sensor multi`) or --simulate N (N > 0)")
    det = _load_detector(args.model, args.pipeline)
    if args.sequence is not None:
        seq = load_sequence(args.sequence)
    else:
        from lsn.sim.multi import simulate_sequence

        seq = simulate_sequence(args.simulate, args.max_people, args.seed)
    frame_id = args.sequence.name if args.sequence is not None else "simulated"
    for k in range(seq.n_frames):
        found = det.detect(seq.frame(k), list(seq.poses))
        if args.json:  # frame k is line k; positions are in the floor frame of the sensor poses
            print(json.dumps(frame_json(frame_id, None, [d.to_json() for d in found])))
        else:
            pos = "; ".join(f"({d.position[0]:.2f}, {d.position[1]:.2f}, {d.position[2]:.2f})" for d in found)
            print(f"frame {k}: {len(found)} people {pos}")
    return 0


def _add_bench(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", type=Path, default=None, help="model path (default: the shipped one)")
    p.add_argument("--frames", type=int_between(1, 50), default=3, help="distinct simulated frames")
    p.add_argument("--repeats", type=positive_int, default=10, help="passes over the frames")
    p.add_argument("--sensors", type=int_between(1, 16), default=6, help="ceiling Kinect v2 sensors")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help="detector config, as for `lsn detect voxel` (default: the model's own)")
    p.add_argument("--threads", type=non_negative_int, default=None,
                   help="torch threads of the classify stage (default: the detector's, as `lsn detect voxel`: 1; "
                   "0: torch's own)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")


def _run_bench(args: argparse.Namespace) -> int:
    from lsn.cli.bench_voxel import BenchConfig, run_bench

    det = _load_detector(args.model, args.pipeline)
    res = run_bench(det, BenchConfig(frames=args.frames, repeats=args.repeats, sensors=args.sensors,
                                     threads=args.threads))
    res["command"] = (f"lsn bench voxel --frames {args.frames} --repeats {args.repeats} --sensors {args.sensors}"
                      + (f" --threads {args.threads}" if args.threads is not None else "")
                      + (f" --model {args.model}" if args.model else "")
                      + (f" --pipeline {args.pipeline}" if args.pipeline else ""))
    if args.json:
        print(json.dumps(res, indent=1))
    else:
        ms = res["ms_per_stage"]
        print(f"{res['frames_per_second']:.1f} merged frames/s of {res['sensors']} sensors "
              f"({res['points_per_frame']:.0f} points a frame, {res['candidates_per_frame']:.1f} candidates)")
        print("ms per stage (wall): " + ", ".join(f"{k} {v:.1f}" for k, v in ms.items()))
        print("ms per stage (CPU):  " + ", ".join(f"{k} {v:.1f}" for k, v in res["cpu_ms_per_stage"].items()))
        print(f"CPU time {res['cpu_ms_per_frame']:.1f} ms a frame ({res['frames_per_cpu_second']:.1f} frames per CPU second)")
        print(f"peak traced memory {res['peak_traced_mb']:.1f} MB, max RSS {res['max_rss_mb']:.0f} MB")
        print(f"floor: {res['floor']}; threads: {res['threads']}")
    sys.stdout.flush()
    return 0


COMMANDS = [
    Command("train", "voxel-images", "train the voxel CNN on flattened Human/NotHuman images", _add_train, _run_train),
    Command("eval", "voxel-images", "accuracy of a voxel CNN model on flattened Human/NotHuman images",
            _add_eval, _run_eval),
    Command("detect", "voxel", "people in a multi-sensor depth sequence (voxel CNN detector)", _add_detect, _run_detect),
    Command("bench", "voxel", "speed of the voxel CNN detector: merge, cluster, flatten, classify", _add_bench,
            _run_bench),
]
