"""The laser commands: ``lsn detect laser``, ``lsn train laser``, ``lsn bench laser``."""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from lsn.cli import Command, check_score, non_negative_int, positive_int
from lsn.config import load_toml, pipeline_names, pipeline_path, to_dict
from lsn.errors import InputError, OutputError

if TYPE_CHECKING:
    from lsn.laser.detector import LaserDetectorConfig, LaserLegDetector

log = logging.getLogger(__name__)

_PIPELINE_HELP = f"a name in pipelines/ ({', '.join(pipeline_names('laser_'))}) or a .toml file"


def _config(pipeline: str | None) -> LaserDetectorConfig | None:
    from lsn.laser.detector import LaserDetectorConfig  # lazy: keeps lsn --help fast

    return load_toml(LaserDetectorConfig, pipeline_path(pipeline, prefix="laser_")) if pipeline else None


def _load_detector(model: str | None, pipeline: str | None, threshold: float | None = None) -> LaserLegDetector:
    """The model (default: the shipped one) with the pipeline's settings and, if given, its person threshold."""
    import dataclasses

    from lsn.laser.detector import DEFAULT_MODEL, LaserLegDetector  # lazy: keeps lsn --help fast

    check_score("--threshold", threshold)
    det = LaserLegDetector.load(Path(model) if model else DEFAULT_MODEL, _config(pipeline))
    if threshold is None:
        return det
    cfg = det.config
    return det.with_config(dataclasses.replace(cfg, pairing=dataclasses.replace(cfg.pairing, min_score=threshold)))


# ------------------------------------------------------------------------------------ detect


def _detect_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("bag", help="a ROS bag (.bag, ROS 2 folder, or .bag.zip) holding sensor_msgs/LaserScan")
    p.add_argument("--topic", default="/scan", help="the LaserScan topic (default /scan)")
    p.add_argument("--model", default=None, help="a laser model file (default: the one shipped with lsn)")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help=f"a preset overriding segmentation/pairing: {_PIPELINE_HELP}")
    p.add_argument("--threshold", type=float, default=None, metavar="SCORE",
                   help="people whose person score (0-1, in the output) is lower are dropped (default: the model's "
                   "pairing.min_score, 0.5 for the shipped one, and 0.3 while the scanner stands still, where the static "
                   "background drops the clutter; given, it holds still or moving; higher: fewer false people, fewer "
                   "people found)")
    p.add_argument("--json", action="store_true", help="one JSON frame per scan: people and legs (README: Output schema)")
    p.add_argument("--batch", type=positive_int, default=256, help="scans processed at once (default 256)")
    p.add_argument("--keep-static", action="store_true",
                   help="also report people standing on what never moved (by default a still scanner's static "
                   "background, lsn.background, drops them once the beams have seen them for 5 s with nothing farther "
                   "seen there, unless they score >= 0.97; a moving robot gets no suppression), and keep the person "
                   "threshold at 0.5 while the scanner stands still")
    p.add_argument("--no-lookahead", action="store_true",
                   help="judge each scan by the scans before it only (as a live scanner's are); by default the static "
                   "background first sees the recording's first 5 s, so that a chair is no person in those scans either")


def _detect(args: argparse.Namespace) -> int:
    from lsn.io.bag import iter_scans

    if args.batch < 1:
        raise InputError(f"--batch must be >= 1, got {args.batch}")
    det = _load_detector(args.model, args.pipeline, args.threshold)
    background = None
    if not args.keep_static:  # a threshold asked for holds while the scanner is still too
        from lsn.laser.detector import SCAN_BACKGROUND

        still = SCAN_BACKGROUND.still_min_score if args.threshold is None else args.threshold
        background = det.static_background(dataclasses.replace(SCAN_BACKGROUND, still_min_score=still))
    if background is not None and not args.no_lookahead:
        det.prime_background(background, iter_scans(args.bag, args.topic))
    out = sys.stdout
    buf = []

    def flush() -> None:
        for d in det.detect_batch(buf, background=background):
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
        if background is not None and not args.json and "n_frames_" in vars(background):
            out.write(f"static background: dropped {background.n_suppressed_} people on what never moved "
                      f"(restarted {background.n_resets_} times)\n")
        out.flush()
    except BrokenPipeError:  # the reader (e.g. `head`) stopped listening
        return 0
    return 0


# ------------------------------------------------------------------------------------ train


def _train_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--positive", nargs="*", default=None,
                   help="bags with /training_scan + /leg_cluster_positions (default: the six shared positive bags)")
    p.add_argument("--negative", nargs="*", default=None,
                   help="bags with nobody in them (default: the shared negative_2.bag)")
    p.add_argument("--negative-topics", nargs="+", default=None, metavar="TOPIC",
                   help="LaserScan topics of the negative bags to train on (default: all of them); leave one out to "
                   "keep it for measuring false people, e.g. --negative-topics /left_scan /right_scan")
    p.add_argument("--pipeline", default=None, metavar="NAME|TOML",
                   help=f"a preset (features, classifier, ...): {_PIPELINE_HELP}")
    p.add_argument("--sim-scanners", nargs="*", default=None, metavar="PRESET",
                   help="simulated scanner presets to train on as well (default: "
                   "lsn.studies.laser_sim.PEOPLE_SCANNERS; none given: real bags only)")
    p.add_argument("--sim-only", action="store_true", help="train on the simulated scanners only (no real bag)")
    p.add_argument("--sim-sequences", type=non_negative_int, default=None,
                   help="simulated rooms with walking people per scanner (default 6)")
    p.add_argument("--sim-empty", type=non_negative_int, default=None,
                   help="simulated furnished rooms with nobody per scanner (default 2)")
    p.add_argument("--sim-frames", type=positive_int, default=None, help="scans per simulated room (default 30)")
    p.add_argument("--decimate", type=positive_int, nargs="+", default=None, metavar="K",
                   help="the real bags are also read with every K-th beam (default 1 2 3: 0.35, 0.70, 1.05 deg)")
    p.add_argument("--out", required=True, help="model file to write (.npz)")
    p.add_argument("--seed", type=non_negative_int, default=0, help="random seed of the simulation and classifiers")
    p.add_argument("--overwrite", action="store_true", help="replace --out if it exists")


def _train(args: argparse.Namespace) -> int:
    import dataclasses

    from lsn.cli.output import check_file
    from lsn.data import data_dir
    from lsn.io.bag import list_topics
    from lsn.laser.data import LEG_TRACKER_DIR, NEGATIVE_BAGS, POSITIVE_BAGS, ClusterSet  # lazy: keeps lsn --help fast
    from lsn.laser.detector import LaserDetectorConfig
    from lsn.studies.laser_training import (
        LaserTrainingConfig,
        real_training_data,
        sim_training_data,
        train_detector,
    )

    named = Path(args.out)
    out = named if named.suffix == ".npz" else named.with_name(named.name + ".npz")  # what save_model_file writes
    if out != named and (named.exists() or named.is_symlink()):  # `--out existing.png` / `--out folder`: not X.npz beside it
        raise OutputError(f"--out {named}: exists (a model is written to {out.name}); give a new name ending in .npz")
    check_file(out, overwrite=args.overwrite)  # before the training, not after it
    cfg = _config(args.pipeline) or LaserDetectorConfig()
    changes: dict = {"seed": args.seed}
    if args.sim_scanners is not None:
        changes["sim_scanners"] = tuple(args.sim_scanners)
    for key, value in (("sim_sequences", args.sim_sequences), ("sim_empty_sequences", args.sim_empty),
                       ("sim_frames", args.sim_frames), ("decimate", args.decimate)):
        if value is not None:
            changes[key] = tuple(value) if isinstance(value, list) else value
    training = dataclasses.replace(LaserTrainingConfig(), **changes)
    if args.sim_only and not training.sim_scanners:
        raise InputError("--sim-only needs simulated scanners (--sim-scanners)")
    root = data_dir().joinpath(*LEG_TRACKER_DIR)
    pos = [Path(p) for p in args.positive] if args.positive is not None else [root / b for b in POSITIVE_BAGS]
    neg = [Path(p) for p in args.negative] if args.negative is not None else [root / b for b in NEGATIVE_BAGS]
    negative = []
    for p in neg:
        topics = [t for t, ty in list_topics(p).items() if ty.replace("/msg/", "/") == "sensor_msgs/LaserScan"]
        if args.negative_topics is not None:
            missing = sorted(set(args.negative_topics) - set(topics))
            if missing:
                raise InputError(f"--negative-topics: {p.name} has no LaserScan topic {', '.join(missing)} "
                                 f"(it has {', '.join(topics)})")
            topics = [t for t in topics if t in args.negative_topics]
        negative.append((p, topics))
    sets = [] if args.sim_only else [real_training_data(cfg, training, pos, negative)]
    sim = sim_training_data(cfg, training)
    if sim is not None:
        sets.append(sim)
    if not sets:
        raise InputError("nothing to train on: no real bag and no simulated scanner")
    data = ClusterSet.concatenate(sets)
    info = {
        "positive_bags": [] if args.sim_only else [p.name for p in pos],
        "negative_bags": [] if args.sim_only else [p.name for p in neg],
        "negative_topics": {} if args.sim_only else {p.name: list(t) for p, t in negative},
        "simulated_scanners": list(training.sim_scanners),
        "seed": args.seed,
        "pipeline": pipeline_path(args.pipeline).name if args.pipeline else None,
        "made_by": "lsn train laser",
    }
    det = train_detector(cfg, training, data, info)
    path = det.save(out)
    t = det.training_info_
    print(f"wrote {path}: {cfg.classifier.kind} on {t['clusters']} clusters ({t['legs']} legs, "
          f"{t['hard_negatives']} hard negatives) from {t['recordings']} recordings; person model on "
          f"{t['person_hypotheses']} hypotheses; scanners: {', '.join(t['scanners'])}; features {cfg.features.set}")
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
    Command("train", "laser", "train the laser detector on the real bags (and their beams decimated) and simulated scanners", _train_args, _train),
    Command("bench", "laser", "speed of the laser detector (scans/s, ms per stage)", _bench_args, _bench),
]
