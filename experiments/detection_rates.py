"""Detection rates by pose and motion (the LSN paper's Objective 2, Table 1), in simulation.

Ten simulated subjects (heights 1.55-1.92 m, builds slim to heavy, both sexes), for each of the
six test cases a still robot camera (1.0-1.4 m, in a room corner) and ``--frames`` frames:
standing, sitting (on a chair), partially occluded (behind an 80 cm cupboard, >= 30 % of the
body hidden), not moving, random walking (a building entrance, groups of one to five), random
running (jogging, 2.5-3.5 m/s). Environments: the laboratory and the living room (alternate
subjects; walking at the entrance), rooms from lsn.sim.rooms that the shipped model never saw
(different seeds, room generator). The shipped default model (lsn/models/rgbd_default.npz)
detects; detections are matched to people by Hungarian assignment within 0.5 m on the floor.

``--background office`` puts the same subjects and cases into the real people-free Kinect cloud
of that scene (composite frames, :mod:`lsn.sim.composite`: its camera, its free floor, its
clutter and missing data); ``--sensor realistic`` renders them with a harsher Kinect model
(literature noise, projector shadows; :data:`lsn.studies.rgbd.SENSORS`). Every miss is put down
to a cause (:func:`lsn.studies.rgbd.miss_causes`: little in sight, merged with something else,
rejected by the forest, or lost in the assembly).

Writes results/detection_rates/ (or --out): table1.csv (per case: frames, people, detection
rate, false positives per frame, the paper's rate, misses by cause), subjects.csv (per case and
subject), config.json, table1.png.

    lsn experiment detection_rates [--jobs 2] [--frames 200] [--quick] [--background office] [--sensor realistic]
    lsn plot results/detection_rates
"""

from __future__ import annotations

import argparse
import logging
import time
from pathlib import Path

import numpy as np

from lsn.errors import ConfigError
from lsn.studies import rgbd
from lsn.studies.experiment import pyplot, read_csv, results_root, save_figure, write_csv, write_run_config
from lsn.studies.runner import StudyRunner, add_arguments

log = logging.getLogger("detection_rates")

CATEGORY = {"standing": "pose", "sitting": "pose", "occluded": "pose", "not_moving": "motion",
            "walking": "motion", "running": "motion"}


def parse(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="lsn experiment detection_rates", description=__doc__.splitlines()[0])
    add_arguments(p)
    p.add_argument("--frames", type=int, default=None, help="frames per subject and case (full 200, quick 3)")
    p.add_argument("--subjects", type=int, default=None, help="simulated subjects (full 10, quick 1)")
    p.add_argument("--cases", nargs="+", choices=rgbd.CASES, default=None, help="test cases (default all six)")
    p.add_argument("--case-frames", nargs="+", default=[], metavar="CASE=N",
                   help="frames per subject for some cases instead of --frames (e.g. occluded=3)")
    p.add_argument("--model", type=str, default="", help="model file (default: the shipped model)")
    p.add_argument("--background", default="", metavar="SCENE",
                   help="composite frames: the simulated people in this real people-free Kinect scene (office) "
                        "instead of simulated rooms")
    p.add_argument("--sensor", choices=tuple(rgbd.SENSORS), default="kinect_v1",
                   help="simulated depth sensor: the Kinect v1 model or the realistic one (literature noise, "
                        "projector shadows)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse(argv)
    frames = args.frames or (3 if args.quick else 200)
    n_subjects = args.subjects or (1 if args.quick else 10)
    cases = tuple(args.cases or rgbd.CASES)
    per_case = {c: frames for c in cases}
    for item in args.case_frames:
        name, _, n = item.partition("=")
        if name not in per_case or not n.isdigit() or int(n) < 1:
            raise ConfigError(f"--case-frames: expected CASE=N with CASE one of {cases}, got {item!r}")
        per_case[name] = int(n)
    out = Path(args.out) if args.out else results_root() / "detection_rates"
    t0 = time.perf_counter()
    jobs = [(case, s, per_case[case], args.seed, max(n_subjects, 10), args.model, 0.5, args.background, args.sensor)
            for case in cases for s in range(n_subjects)]
    with StudyRunner.from_args(args) as runner:
        per = runner.map(rgbd.detection_case, jobs, desc="subjects x cases")
    elapsed = time.perf_counter() - t0
    write_csv(out / "subjects.csv", per)
    rows = []
    for case in cases:
        rr = [r for r in per if r["case"] == case]
        people = sum(r["people"] for r in rr)
        n = sum(r["frames"] for r in rr)
        hid = [r["mean_hidden"] for r in rr if np.isfinite(r["mean_hidden"])]
        rows.append({"case": case, "category": CATEGORY[case],
                     "environments": " ".join(sorted({r["environment"] for r in rr})),
                     "subjects": len(rr), "frames": n, "people": people, "detected": sum(r["detected"] for r in rr),
                     "detection_rate_pct": 100.0 * sum(r["detected"] for r in rr) / max(people, 1),
                     "subject_rate_std_pct": float(np.std([100.0 * r["detected"] / r["people"] for r in rr if r["people"]])),
                     "fp_per_frame": sum(r["false_positives"] for r in rr) / max(n, 1),
                     "mean_hidden_pct": 100.0 * float(np.mean(hid)) if hid else float("nan"),
                     "paper_pct": rgbd.PAPER_TABLE1[case],
                     **{f"miss_{k}": sum(r[f"miss_{k}"] for r in rr) for k in rgbd.MISS_CAUSES}})
    write_csv(out / "table1.csv", rows)
    bodies = rgbd.subjects(max(n_subjects, 10), args.seed)[:n_subjects]
    write_run_config(out, {"study": "detection_rates", "quick": args.quick, "frames_per_subject": per_case,
                           "subjects": n_subjects, "cases": cases, "seed": args.seed,
                           "model": args.model or "lsn/models/rgbd_default.npz", "match_radius_m": 0.5,
                           "background": args.background or None, "sensor": args.sensor,
                           "subject_bodies": [{"height": b.height, "build": b.build, "sex": b.sex,
                                               "clothing": b.clothing} for b in bodies],
                           "jobs": args.jobs, "backend": args.backend, "seconds": round(elapsed, 1)})
    plot(out)
    return 0


def plot(results_dir: Path) -> list[Path]:
    """Redraw table1.png (ours beside the paper's) from table1.csv."""
    plt = pyplot()

    results_dir = Path(results_dir)
    rows = read_csv(results_dir / "table1.csv")
    names = [r["case"].replace("_", " ") for r in rows]
    ours = [float(r["detection_rate_pct"]) for r in rows]
    paper = [float(r["paper_pct"]) for r in rows]
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(7.5, 4))
    ax.bar(x - 0.2, ours, 0.4, label="lsn (simulated)")
    ax.bar(x + 0.2, paper, 0.4, label="paper (real Kinect)")
    for i, r in enumerate(rows):
        ax.text(x[i] - 0.2, ours[i] + 1, f"{ours[i]:.1f}\n{float(r['fp_per_frame']):.2f} FP/f", ha="center", fontsize=7)
    ax.set_xticks(x, names)
    ax.set_ylim(0, 115)
    ax.set_ylabel("detection rate (%)")
    ax.set_title("Table 1: detection rate by pose and motion")
    ax.legend(loc="lower right", fontsize=8)
    path = save_figure(fig, results_dir / "table1.png")
    return [path]


if __name__ == "__main__":
    raise SystemExit(main())
