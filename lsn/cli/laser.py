"""The laser commands: ``lsn detect laser``, ``lsn train laser``, ``lsn bench laser``."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from lsn.cli import Command, non_negative_int, positive_int
from lsn.config import load_toml, pipeline_names, pipeline_path, to_dict
from lsn.errors import InputError, OutputError

if TYPE_CHECKING:
    from lsn.laser.detector import LaserDetectorConfig, LaserLegDetector

log = logging.getLogger(__name__)

_PIPELINE_HELP = f"a name in pipelines/ ({', '.join(pipeline_names('laser_'))}) or a .toml file"


def _config(pipeline: str | None) -> LaserDetectorConfig | None:
    from lsn.laser.detector import LaserDetectorConfig  # lazy: keeps lsn --help fast

    return load_toml(LaserDetectorConfig, pipeline_path(pipeline, prefix="laser_")) if pipeline else None


def _load_detector(model: str | None, pipeline: str | None) -> LaserLegDetector:
    from lsn.laser.detector import DEFAULT_MODEL, LaserLegDetector  # lazy: keeps lsn --help fast

    path = Path(model) if model else DEFAULT_MODEL
    return LaserLegDetector.load(path, _config(pipeline))


# ------------------------------------------------------------------------------------ detect


def _detect_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="a ROS bag (.bag, ROS 2 folder, or .bag.zip) holding sensor_msgs/LaserScan")
    p.add_argument("--topic", default="/scan", help="the LaserScan topic (default /scan)")
    p.add_argument("--model", default=None, help="a laser model file (default: the one shipped with lsn)")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help=f"a preset overriding segmentation/pairing: {_PIPELINE_HELP}")
    p.add_argument("--json", action="store_true", help="one JSON frame per scan: people and legs (README: Output schema)")
    p.add_argument("--batch", type=positive_int, default=256, help="scans processed at once (default 256)")


def _detect(args: argparse.Namespace) -> int:
    from lsn.io.bag import iter_scans

    if args.batch < 1:
        raise InputError(f"--batch must be >= 1, got {args.batch}")
    det = _load_detector(args.model, args.pipeline)
    out = sys.stdout
    buf = []

    def flush() -> None:
        for d in det.detect_batch(buf):
            if args.json:
                out.write(json.dumps(d.to_json()) + "\n")  # lsn.io.detections.frame_json
            else:
                people = " ".join(f"({p[0]:.2f},{p[1]:.2f}):{s:.2f}" for p, s in zip(d.people.positions, d.people.scores))
                out.write(f"{d.stamp:.3f}  legs {len(d.legs)}  people {len(d.people)}  {people}\n")
        buf.clear()

    try:
        for scan in iter_scans(args.bag, args.topic):
            buf.append(scan)
            if len(buf) >= args.batch:
                flush()
        if buf:
            flush()
        out.flush()
    except BrokenPipeError:  # the reader (e.g. `head`) stopped listening
        return 0
    return 0


# ------------------------------------------------------------------------------------ train


def _train_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--positive", nargs="*", default=None,
                   help="bags with /training_scan + /leg_cluster_positions (default: the six shared positive bags)")
    p.add_argument("--negative", nargs="*", default=None,
                   help="bags with nobody in them, all LaserScan topics used (default: the shared negative_2.bag)")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help=f"a preset (features, classifier, ...): {_PIPELINE_HELP}")
    p.add_argument("--out", required=True, help="model file to write (.npz)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="random seed of the classifier")
    p.add_argument("--overwrite", action="store_true", help="replace --out if it exists")


def _train(args: argparse.Namespace) -> int:
    from lsn.cli.output import check_file
    from lsn.data import data_dir
    from lsn.io.bag import list_topics
    from lsn.laser.data import (  # lazy: keeps lsn --help fast
        LEG_TRACKER_DIR,
        NEGATIVE_BAGS,
        POSITIVE_BAGS,
        ClusterSet,
        load_negative_bag,
        load_positive_bag,
    )
    from lsn.laser.detector import LaserDetectorConfig, LaserLegDetector

    named = Path(args.out)
    out = named if named.suffix == ".npz" else named.with_name(named.name + ".npz")  # what save_model_file writes
    if out != named and (named.exists() or named.is_symlink()):  # `--out existing.png` / `--out folder`: not X.npz beside it
        raise OutputError(f"--out {named}: exists (a model is written to {out.name}); give a new name ending in .npz")
    check_file(out, overwrite=args.overwrite)  # before the training, not after it
    cfg = _config(args.pipeline) or LaserDetectorConfig()
    root = data_dir().joinpath(*LEG_TRACKER_DIR)
    pos = [Path(p) for p in args.positive] if args.positive is not None else [root / b for b in POSITIVE_BAGS]
    neg = [Path(p) for p in args.negative] if args.negative is not None else [root / b for b in NEGATIVE_BAGS]
    sets = [load_positive_bag(p, cfg.segmentation, cfg.features) for p in pos]
    for p in neg:
        topics = [t for t, ty in list_topics(p).items() if ty.replace("/msg/", "/") == "sensor_msgs/LaserScan"]
        sets.append(load_negative_bag(p, cfg.segmentation, cfg.features, topics=topics))
    data = ClusterSet.concatenate(sets)
    info = {
        "positive_bags": [p.name for p in pos],
        "negative_bags": [p.name for p in neg],
        "clusters": len(data),
        "legs": int(data.y.sum()),
        "per_source": data.stats,
        "seed": args.seed,
        "pipeline": pipeline_path(args.pipeline).name if args.pipeline else None,
        "made_by": "lsn train laser",
    }
    det = LaserLegDetector(cfg, random_state=args.seed).fit(data.X, data.y, training_info=info)
    path = det.save(out)
    print(f"wrote {path}: {cfg.classifier.kind} on {len(data)} clusters ({int(data.y.sum())} legs), "
          f"features {cfg.features.set}")
    log.info("config %s", to_dict(cfg))
    return 0


# ------------------------------------------------------------------------------------ bench


def _bench_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", nargs="?", default=None,
                   help="a bag of scans (default: the /training_scan of the six shared positive bags, 768 beams)")
    p.add_argument("--topic", default="/scan", help="LaserScan topic of BAG (default /scan)")
    p.add_argument("--model", default=None, help="model file (default: the shipped one)")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML", help=f"a preset: {_PIPELINE_HELP}")
    p.add_argument("--batch", type=positive_int, default=256, help="scans per detect_batch call (default 256)")
    p.add_argument("--repeat", type=positive_int, default=5, help="runs per measurement; the fastest counts (default 5)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")


def _bench(args: argparse.Namespace) -> int:
    from lsn.cli.bench_laser import bench, describe

    det = _load_detector(args.model, args.pipeline)
    if args.bag:
        from lsn.io.bag import read_scans

        scans = read_scans(args.bag, args.topic)
        source = f"{args.bag}:{args.topic}"
    else:
        from lsn.data import data_dir
        from lsn.laser.data import LEG_TRACKER_DIR, POSITIVE_BAGS

        root = data_dir().joinpath(*LEG_TRACKER_DIR)
        if root.is_dir():
            from lsn.io.bag import read_scans

            scans = [s for b in POSITIVE_BAGS for s in read_scans(root / b, "/training_scan")]
            source = "shared positive bags /training_scan"
        else:
            from lsn.cli.bench_laser import synthetic_scans

            scans = synthetic_scans(1000)
            source = "synthetic 768-beam scans (shared data not found)"
    result = bench(det, scans, batch_size=args.batch, repeat=args.repeat)
    result["source"] = source
    result["pipeline"] = args.pipeline or "the model's own config (as `lsn detect laser`)"
    print(json.dumps(result) if args.json else describe(result) + f"\n  data: {source}; pipeline: {result['pipeline']}")
    return 0


COMMANDS = [
    Command("detect", "laser", "legs and people in the LaserScans of a bag (one line or JSON object per scan)",
            _detect_args, _detect),
    Command("train", "laser", "train the laser leg classifier from positive and negative bags", _train_args, _train),
    Command("bench", "laser", "speed of the laser detector (scans/s, ms per stage)", _bench_args, _bench),
]
