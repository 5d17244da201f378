"""``lsn simulate``: write a simulated sequence (clouds or scans, labels, manifest) to a folder."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from lsn.cli import Command, non_negative_int, positive_int
from lsn.config import load_toml

# What --help lists; lsn.sim.sequence.SequenceConfig checks the values (it imports Open3D, which
# `lsn simulate --help` must not wait for). tests/core/test_cli_forms.py keeps the lists equal.
SCENE_HELP = "office, laboratory, corridor, living_room, entrance or outdoor"
SENSOR_HELP = "rgbd (a robot's Kinect v1), laser (a 2D scanner) or multi (fixed wall Kinect v2)"


def _add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, required=True, help="folder to write (must be empty unless --overwrite)")
    p.add_argument("--scene", default=None, metavar="KIND", help=f"scene kind: {SCENE_HELP} (default office)")
    p.add_argument("--sensor", default=None, metavar="KIND",
                   help=f"{SENSOR_HELP} (default rgbd; `lsn detect voxel DIR` reads a multi folder)")
    p.add_argument("--frames", type=positive_int, default=None, help="number of frames (default 10)")
    p.add_argument("--people", type=non_negative_int, default=None, help="number of people (default 3)")
    p.add_argument("--seed", type=non_negative_int, default=None, help="random seed (default 0)")
    p.add_argument("--format", choices=("pcd", "ply", "npz"), default=None, help="cloud file format (default pcd)")
    p.add_argument("--config", type=Path, default=None,
                   help="TOML file of SequenceConfig settings (sensor models, rates...); the options above override it")
    p.add_argument("--overwrite", action="store_true", help="write into a non-empty folder, replacing files")


def _run(args: argparse.Namespace) -> int:
    from lsn.cli.output import check_folder
    from lsn.sim.sequence import SequenceConfig, write_sequence  # lazy: keeps lsn --help fast

    check_folder(args.out, overwrite=args.overwrite)  # before simulating
    config = load_toml(SequenceConfig, args.config) if args.config is not None else SequenceConfig()
    overrides = {
        "scene": args.scene, "sensor": args.sensor, "n_frames": args.frames, "n_people": args.people,
        "seed": args.seed, "cloud_format": args.format,
    }
    config = dataclasses.replace(config, **{k: v for k, v in overrides.items() if v is not None})
    manifest = write_sequence(config, args.out, overwrite=args.overwrite)
    print(f"wrote {config.n_frames} {config.sensor} frames ({config.scene} scene, {config.n_people} people): {manifest}")
    return 0


def _add_bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--repeat", type=positive_int, default=20, help="timed runs per case")
    p.add_argument("--seed", type=non_negative_int, default=0, help="seed of the benchmark office")


def _run_bench(args: argparse.Namespace) -> int:
    from lsn.cli.bench_sim import main

    return main(["--repeat", str(args.repeat), "--seed", str(args.seed)])


COMMANDS = [
    Command(
        verb="simulate",
        target=None,
        help="write a simulated sequence (clouds or scans, labels, manifest) to a folder",
        add_arguments=_add_arguments,
        run=_run,
    ),
    Command(
        verb="bench",
        target="sim",
        help="time the simulated sensors (Kinect frame, laser scans, wall sensors) on an office with three people",
        add_arguments=_add_bench_arguments,
        run=_run_bench,
    ),
]
